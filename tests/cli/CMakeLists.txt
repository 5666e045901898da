# hf-core CLI tests: tests/cli/test_cli.py runs hf-core with good and bad arguments and files and
# checks the JSON against tomllib + numpy references. One CTest test per case.
#
# These tests are never skipped silently: without hf-core or without a Python that can run them
# (>= 3.11 for tomllib, with numpy) the configure step fails and says why. The interpreter is
# HF_PYTHON (default: the venv tools/setup creates); the way out for a build without tests is
# -DHF_BUILD_TESTS=OFF, not a quiet gap in the test list.
set(HF_PYTHON "/var/cache/holdfast/venv/bin/python" CACHE FILEPATH "holdfast venv Python")
if(NOT TARGET hf-core OR NOT TARGET hf_port)
  message(FATAL_ERROR "tests/cli: the targets hf-core and hf_port are needed for the CLI tests")
endif()
execute_process(
  COMMAND "${HF_PYTHON}" -c "import sys, tomllib, numpy; print(f'Python {sys.version.split()[0]}, numpy {numpy.__version__}')"
  RESULT_VARIABLE hf_cli_py_rc OUTPUT_VARIABLE hf_cli_py_out ERROR_VARIABLE hf_cli_py_err
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_STRIP_TRAILING_WHITESPACE)
if(NOT hf_cli_py_rc EQUAL 0)
  if(NOT EXISTS "${HF_PYTHON}")
    set(hf_cli_py_why "no such file")
  else()
    string(REGEX REPLACE ".*\n" "" hf_cli_py_why "${hf_cli_py_err}") # the exception line
    set(hf_cli_py_why "exit ${hf_cli_py_rc}: ${hf_cli_py_why}")
  endif()
  message(FATAL_ERROR
    "tests/cli: the CLI tests need Python >= 3.11 (tomllib) with numpy; HF_PYTHON=${HF_PYTHON} "
    "cannot run them (${hf_cli_py_why}). Run tools/setup (it creates that venv), pass "
    "-DHF_PYTHON=<a python3 with numpy>, or configure with -DHF_BUILD_TESTS=OFF.")
endif()
message(STATUS "tests/cli: ${hf_cli_py_out} at ${HF_PYTHON}")

set(hf_cli_emu "")
if(CMAKE_CROSSCOMPILING_EMULATOR)
  list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " hf_cli_emu)
endif()
set(hf_cli_float "")
if(NOT HF_REAL_DOUBLE)
  set(hf_cli_float "--float")
endif()
set(HF_CLI_CASES help usage_errors bad_files describe_matches_reference alloc_walsh_rov
                 alloc_minpower_tanker alloc_auto_method estimate_rows_and_bad_input
                 describe_noise_levels)
foreach(case ${HF_CLI_CASES})
  add_test(NAME test_cli__${case}
           COMMAND ${HF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.py
                   --exe $<TARGET_FILE:hf-core> --emulator "${hf_cli_emu}"
                   --src ${PROJECT_SOURCE_DIR} ${hf_cli_float} ${case})
  set_tests_properties(test_cli__${case} PROPERTIES TIMEOUT 300)
endforeach()
# hf-core estimate against an independent numpy LF + WF simulation (requirement: LF RMS error
# <= 30 % of the raw measurement's RMS deviation from the true LF pose).
add_test(NAME test_cli__estimate_lf_error_below_30pct
         COMMAND ${HF_PYTHON} ${PROJECT_SOURCE_DIR}/tests/ref/gen_ekf.py
                 --hf-core $<TARGET_FILE:hf-core> --emulator "${hf_cli_emu}"
                 --vessel ${PROJECT_SOURCE_DIR}/config/vessels/shuttle_tanker.toml)
set_tests_properties(test_cli__estimate_lf_error_below_30pct PROPERTIES TIMEOUT 600)

# Differential test of the TOML parser against tomllib on random mutants (test_toml_diff.py).
add_executable(hf_toml_dump ${CMAKE_CURRENT_SOURCE_DIR}/hf_toml_dump.c)
target_link_libraries(hf_toml_dump PRIVATE hf_port m)
hf_target_warnings(hf_toml_dump)
add_test(NAME test_toml__differential_vs_tomllib
         COMMAND ${HF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_toml_diff.py
                 --dump $<TARGET_FILE:hf_toml_dump> --emulator "${hf_cli_emu}"
                 --src ${PROJECT_SOURCE_DIR})
set_tests_properties(test_toml__differential_vs_tomllib PROPERTIES TIMEOUT 600)
