# hf-plant: scenario files, CLI, LCM I/O and CSV around the physics of plant_sim/model.
# hf_plant_app (static) holds everything but main() so tests/plant_app can link it.
add_library(hf_plant_app STATIC scenario.cpp cli.cpp)
target_include_directories(hf_plant_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hf_plant_app PUBLIC hf_port hf_lcm_cpp)
hf_target_warnings(hf_plant_app)

# The executable needs the physics library with its sources (plant_sim/model/src/*.cpp).
# While the physics is being written, build the executable only once Plant::load exists.
file(GLOB _hf_model_src ${PROJECT_SOURCE_DIR}/plant_sim/model/src/*.cpp)
set(_hf_have_plant OFF)
foreach(f ${_hf_model_src})
  file(STRINGS ${f} _hit REGEX "Plant::load")
  if(_hit)
    set(_hf_have_plant ON)
  endif()
endforeach()
if(TARGET hf_plant_model AND _hf_have_plant)
  add_executable(hf-plant main.cpp runner.cpp)
  # Scenario files may name their vessel relative to the repo root.
  target_compile_definitions(hf-plant PRIVATE HF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(hf-plant PRIVATE hf_plant_app hf_plant_model hf_lcm_cpp)
  hf_target_warnings(hf-plant)
else()
  message(STATUS "hf-plant: plant_sim/model has no sources yet, not building the executable")
endif()
