# hf_plant_model: the plant physics library (C++17). Public headers in include/hfplant.
file(GLOB HF_PLANT_MODEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(HF_PLANT_MODEL_SOURCES)
  add_library(hf_plant_model STATIC ${HF_PLANT_MODEL_SOURCES})
  target_include_directories(hf_plant_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  # The plant is host-only and always double: it uses the firmware's vessel loader (hf_port)
  # and the double core types.
  target_link_libraries(hf_plant_model PUBLIC hf_port hf_core_f64)
  # -fopenmp-simd: honour the `omp simd` reductions of the slow-drift sums (no OpenMP runtime).
  target_compile_options(hf_plant_model PRIVATE -fno-math-errno -fopenmp-simd)
  hf_target_warnings(hf_plant_model)
else()
  add_library(hf_plant_model INTERFACE)
  target_include_directories(hf_plant_model INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(hf_plant_model INTERFACE hf_port hf_core_f64)
endif()
