# hf_plant_config: the plant simulator's own file readers (C++17, toml++): the schema-checked
# TOML reader and the vessel file ([vessel], [[thruster]]) in plant types. Shared by the physics
# (plant_sim/model) and the application (plant_sim/app). Links no firmware library.
find_path(HF_TOMLPP_INCLUDE_DIR toml++/toml.h)
if(NOT HF_TOMLPP_INCLUDE_DIR)
  message(FATAL_ERROR "plant_sim needs toml++ 3.x (Debian: apt-get install libtomlplusplus-dev; "
                      "tools/setup installs it)")
endif()
add_library(hf_plant_config STATIC src/toml_reader.cpp src/vessel_file.cpp)
target_include_directories(hf_plant_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# toml++ header-only (its default mode): the Debian package's shared library is not used.
target_include_directories(hf_plant_config SYSTEM PUBLIC ${HF_TOMLPP_INCLUDE_DIR})
target_compile_definitions(hf_plant_config PUBLIC TOML_HEADER_ONLY=1 TOML_EXCEPTIONS=1)
hf_target_warnings(hf_plant_config)
