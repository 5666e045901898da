# hf-plant: scenario files, CLI, LCM I/O and CSV around the physics of plant_sim/model.
# hf_plant_app (static) holds everything but main() so tests/plant_app can link it.
add_library(hf_plant_app STATIC scenario.cpp cli.cpp)
target_include_directories(hf_plant_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hf_plant_app PUBLIC hf_port hf_lcm_cpp)
hf_target_warnings(hf_plant_app)

# The executable needs the physics library with its sources (plant_sim/model/src/*.cpp);
# without them plant_sim/model declares hf_plant_model as an INTERFACE library.
get_target_property(_hf_model_type hf_plant_model TYPE)
if(NOT _hf_model_type STREQUAL "INTERFACE_LIBRARY")
  add_executable(hf-plant main.cpp runner.cpp)
  # Scenario files may name their vessel relative to the repo root.
  target_compile_definitions(hf-plant PRIVATE HF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(hf-plant PRIVATE hf_plant_app hf_plant_model hf_lcm_cpp)
  hf_target_warnings(hf-plant)
else()
  message(STATUS "hf-plant: plant_sim/model has no sources yet, not building the executable")
endif()
