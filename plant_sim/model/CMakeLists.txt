# hf_plant_model: the plant physics library (C++17). Public headers in include/hfplant.
# It reads vessel files with the plant's own reader (hf_plant_config), never the firmware's.
file(GLOB HF_PLANT_MODEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(hf_plant_model STATIC ${HF_PLANT_MODEL_SOURCES})
target_include_directories(hf_plant_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hf_plant_model PUBLIC hf_plant_config)
# -fopenmp-simd: honour the `omp simd` reductions of the slow-drift sums (no OpenMP runtime).
target_compile_options(hf_plant_model PRIVATE -fno-math-errno -fopenmp-simd)
hf_target_warnings(hf_plant_model)
