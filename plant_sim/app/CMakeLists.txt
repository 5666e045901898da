# hf-plant: scenario files, CLI, LCM I/O and CSV around the physics of plant_sim/model.
# hf_plant_app (static) holds everything but main() so tests/plant_app can link it.
add_library(hf_plant_app STATIC scenario.cpp cli.cpp)
target_include_directories(hf_plant_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hf_plant_app PUBLIC hf_port hf_lcm_cpp)
hf_target_warnings(hf_plant_app)
