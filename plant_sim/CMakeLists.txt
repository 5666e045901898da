# plant_sim: the C++17 plant simulator. model/ (library hf_plant_model, header hfplant/plant.hpp)
# is the physics; app/ is the hf-plant executable (scenario files, CLI, LCM I/O, CSV).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/model/CMakeLists.txt)
  add_subdirectory(model)
endif()
add_subdirectory(app)
