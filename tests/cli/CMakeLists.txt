# hf-core CLI tests: tests/cli/test_cli.py runs hf-core with good and bad arguments and files and
# checks the JSON against tomllib + numpy references. One CTest test per case.
find_program(HF_PYTHON python3 PATHS /var/cache/holdfast/venv/bin NO_DEFAULT_PATH)
if(TARGET hf-core AND HF_PYTHON)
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
  # hf-core estimate against an independent numpy LF + WF simulation (issue 3: LF RMS error
  # <= 30 % of the raw measurement's RMS deviation from the true LF pose).
  add_test(NAME test_cli__estimate_lf_error_below_30pct
           COMMAND ${HF_PYTHON} ${PROJECT_SOURCE_DIR}/tests/ref/gen_ekf.py
                   --hf-core $<TARGET_FILE:hf-core> --emulator "${hf_cli_emu}"
                   --vessel ${PROJECT_SOURCE_DIR}/config/vessels/shuttle_tanker.toml)
  set_tests_properties(test_cli__estimate_lf_error_below_30pct PROPERTIES TIMEOUT 600)
endif()

# Differential test of the TOML parser against tomllib on random mutants (test_toml_diff.py).
if(TARGET hf_port AND HF_PYTHON)
  add_executable(hf_toml_dump ${CMAKE_CURRENT_SOURCE_DIR}/hf_toml_dump.c)
  target_link_libraries(hf_toml_dump PRIVATE hf_port m)
  hf_target_warnings(hf_toml_dump)
  set(hf_diff_emu "")
  if(CMAKE_CROSSCOMPILING_EMULATOR)
    list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " hf_diff_emu)
  endif()
  add_test(NAME test_toml__differential_vs_tomllib
           COMMAND ${HF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_toml_diff.py
                   --dump $<TARGET_FILE:hf_toml_dump> --emulator "${hf_diff_emu}"
                   --src ${PROJECT_SOURCE_DIR})
  set_tests_properties(test_toml__differential_vs_tomllib PROPERTIES TIMEOUT 600)
endif()
