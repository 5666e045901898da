# Self-test of plant_sim/cmake/hf_plant_independence.cmake (CTest
# test_plant__independence_check_*): a tiny project with a stand-in firmware library and two
# "plant" targets, configured once clean and once per kind of violation (-DCASE=...). The check
# must pass the clean one and fail each violation with a message naming it.
cmake_minimum_required(VERSION 3.20)
project(hf_plant_independence_selftest NONE)
include(${HF_PLANT_CMAKE_DIR}/hf_plant_independence.cmake)

set(fw ${CMAKE_CURRENT_SOURCE_DIR}/fake_firmware)
add_library(hf_core_f64 INTERFACE) # stands for the firmware core
add_library(other_lib INTERFACE)   # a library from outside the firmware
add_library(plant_a INTERFACE)
add_library(plant_b INTERFACE)
target_link_libraries(plant_b INTERFACE plant_a other_lib)
if(CASE STREQUAL "link")
  target_link_libraries(plant_a INTERFACE hf_core_f64)
elseif(CASE STREQUAL "link_only")
  target_link_libraries(plant_a INTERFACE $<LINK_ONLY:hf_port>)
elseif(CASE STREQUAL "include")
  target_include_directories(other_lib INTERFACE ${fw}/core)
elseif(NOT CASE STREQUAL "clean")
  message(FATAL_ERROR "unknown CASE '${CASE}'")
endif()
hf_plant_check_independence(${fw} plant_b)
message(STATUS "independence check passed")
