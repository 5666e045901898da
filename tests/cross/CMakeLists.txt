# tests/cross: LCM on the vehicle computer, in cross builds (the aarch64 preset) where the LCM
# types are built. Both tests run the cross-compiled programs under CMAKE_CROSSCOMPILING_EMULATOR
# (qemu-aarch64-static -L /); liblcm is the aarch64 wheel's, found through the build RPATH.
#   test_cross_lcm    CMocka: C encoding == the host Python types' bytes, exact decode, memq://
#   test_cross_udpm   host publisher -> aarch64 subscriber over udpm ttl=0 in a private network
#                     namespace, and its re-encoded echo back (skipped where unshare -n fails)
if(NOT CMAKE_CROSSCOMPILING OR NOT TARGET hf_lcm_c)
  return()
endif()

# Reference messages from the host's Python types (independent encoder), as a C header.
set(ref_h ${CMAKE_CURRENT_BINARY_DIR}/cross_meas_ref.h)
add_custom_command(
  OUTPUT ${ref_h}
  COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${HF_LCM_PYTHON_DIR}
          ${HF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/gen_cross_ref.py ${ref_h}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gen_cross_ref.py ${HF_LCM_PYTHON_DIR}/holdfast/measurement_t.py
          hf_lcm_gen
  VERBATIM COMMENT "gen_cross_ref.py: reference measurement_t bytes from the host Python types")

add_executable(test_cross_lcm test_cross_lcm.c ${ref_h})
target_include_directories(test_cross_lcm PRIVATE ${CMOCKA_INCLUDE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(test_cross_lcm PRIVATE hf_lcm_c ${CMOCKA_LIBRARY})
hf_target_warnings(test_cross_lcm)
add_test(NAME test_cross_lcm COMMAND test_cross_lcm)
set_tests_properties(test_cross_lcm PROPERTIES ENVIRONMENT "CMOCKA_MESSAGE_OUTPUT=stdout" TIMEOUT 300)

add_executable(hf_cross_lcm_echo hf_cross_lcm_echo.c)
target_link_libraries(hf_cross_lcm_echo PRIVATE hf_lcm_c)
hf_target_warnings(hf_cross_lcm_echo)
list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " hf_cross_emu)
add_test(NAME test_cross_udpm__host_publisher_to_aarch64_subscriber
         COMMAND ${HF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_cross_udpm.py
                 --echo $<TARGET_FILE:hf_cross_lcm_echo> --emulator "${hf_cross_emu}")
set_tests_properties(test_cross_udpm__host_publisher_to_aarch64_subscriber PROPERTIES
                     ENVIRONMENT "PYTHONPATH=${HF_LCM_PYTHON_DIR}" SKIP_RETURN_CODE 77 TIMEOUT 600)

# The deployment stage (cmake --install) is self-contained: docs/vehicle-computer.md.
add_test(NAME test_cross_install__stage_runs_without_the_build_tree
         COMMAND ${HF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_cross_install.py
                 --build ${CMAKE_BINARY_DIR} --cmake ${CMAKE_COMMAND} --src ${PROJECT_SOURCE_DIR}
                 --expect-controller $<TARGET_EXISTS:hf-controller> --emulator "${hf_cross_emu}")
set_tests_properties(test_cross_install__stage_runs_without_the_build_tree PROPERTIES
                     SKIP_RETURN_CODE 77 TIMEOUT 300)
