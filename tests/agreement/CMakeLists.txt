# tests/agreement: the firmware's vessel loader and the plant simulator's own reader agree on
# the shipped vessel files, and the C test builders (tests/support/hf_test_vessels.h) agree
# with them; plus the guard that plant_sim includes no firmware header. A test may link both
# sides; the plant may not (plant_sim/CMakeLists.txt).
if(NOT TARGET hf_plant_config OR NOT TARGET hf_port)
  return()
endif()

add_executable(test_agreement test_agreement.cpp)
target_compile_definitions(test_agreement PRIVATE HF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(test_agreement PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_link_libraries(test_agreement PRIVATE hf_plant_config hf_port)
hf_target_warnings(test_agreement)
add_test(NAME test_agreement__firmware_loader_plant_reader_and_c_builders_agree
         COMMAND test_agreement)
add_test(NAME test_agreement__every_compared_quantity_can_fail COMMAND test_agreement --self-test)

find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(here ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME test_plant__includes_no_firmware_header
         COMMAND ${Python3_EXECUTABLE} ${here}/check_plant_includes.py ${PROJECT_SOURCE_DIR}/plant_sim)
add_test(NAME test_plant__include_guard_self_test
         COMMAND ${Python3_EXECUTABLE} ${here}/check_plant_includes.py --self-test)

# The configure-time closure check of plant_sim itself can fail: it passes a clean project and
# refuses a firmware link, a $<LINK_ONLY:> firmware link and a firmware include directory.
set(indep_src ${here}/independence)
foreach(case clean link link_only include)
  add_test(NAME test_plant__independence_check_${case}
           COMMAND ${CMAKE_COMMAND} -G ${CMAKE_GENERATOR} -S ${indep_src}
                   -B ${CMAKE_CURRENT_BINARY_DIR}/independence_${case}
                   -DCASE=${case} -DHF_PLANT_CMAKE_DIR=${PROJECT_SOURCE_DIR}/plant_sim/cmake)
endforeach()
set_tests_properties(test_plant__independence_check_clean PROPERTIES
                     PASS_REGULAR_EXPRESSION "independence check passed")
set_tests_properties(test_plant__independence_check_link PROPERTIES
                     PASS_REGULAR_EXPRESSION "plant_b links hf_core_f64"
                     FAIL_REGULAR_EXPRESSION "independence check passed")
set_tests_properties(test_plant__independence_check_link_only PROPERTIES
                     PASS_REGULAR_EXPRESSION "plant_b links hf_port"
                     FAIL_REGULAR_EXPRESSION "independence check passed")
set_tests_properties(test_plant__independence_check_include PROPERTIES
                     PASS_REGULAR_EXPRESSION "plant_b \\(through other_lib\\) includes .*fake_firmware/core"
                     FAIL_REGULAR_EXPRESSION "independence check passed")
