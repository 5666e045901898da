# tests/plant_app: the LCM types (wherever they are built) and the hf-plant application
# (scenario loader, CLI, CSV, lockstep over LCM; only where the plant is built: host,
# host-release, host-asan presets).
if(NOT TARGET hf_lcm_c)
  return()
endif()

set(HF_TEST_PY ${HF_PYTHON})
set(here ${CMAKE_CURRENT_SOURCE_DIR})

# Generated C types: round trip, refusal of bad buffers, no heap in encode/decode.
add_executable(test_lcm_types test_lcm_types.c)
target_include_directories(test_lcm_types PRIVATE ${CMOCKA_INCLUDE_DIR})
target_link_libraries(test_lcm_types PRIVATE hf_lcm_c hf_core ${CMOCKA_LIBRARY})
target_link_options(test_lcm_types PRIVATE -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc)
hf_target_warnings(test_lcm_types)
add_test(NAME test_lcm_types COMMAND test_lcm_types)
set_tests_properties(test_lcm_types PROPERTIES ENVIRONMENT "CMOCKA_MESSAGE_OUTPUT=stdout")

# Static rules on the .lcm sources (fixed-size arrays only, timestamp first, comments).
add_test(NAME test_lcm_types__checker_self_test COMMAND ${HF_TEST_PY} ${here}/check_lcm_types.py --self-test)
add_test(NAME test_lcm_types__fixed_size_only COMMAND ${HF_TEST_PY} ${here}/check_lcm_types.py ${HF_LCM_FILES})

# Scenario loader (GoogleTest; links the app library, not the physics). Only where the plant
# is built; the LCM type tests above and below run wherever the types are.
if(TARGET hf_plant_app)
  find_package(GTest REQUIRED)
  add_executable(test_scenario test_scenario.cpp)
  target_compile_definitions(test_scenario PRIVATE HF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(test_scenario PRIVATE hf_plant_app GTest::gtest GTest::gtest_main)
  hf_target_warnings(test_scenario)
  add_test(NAME test_scenario COMMAND test_scenario)
endif()
if(HF_LCM_TYPES_JAR)
  add_test(NAME test_lcm_types__java_jar_has_all_types
           COMMAND ${HF_TEST_PY} ${here}/check_lcm_types.py --jar ${HF_LCM_TYPES_JAR} ${HF_LCM_FILES})
endif()
# Python types: import from the build tree, round trip, constants.
add_test(NAME test_lcm_types__python_round_trip
         COMMAND ${HF_TEST_PY} ${here}/test_lcm_python.py)
set_tests_properties(test_lcm_types__python_round_trip PROPERTIES
                     ENVIRONMENT "PYTHONPATH=${HF_LCM_PYTHON_DIR}")

# hf-plant end to end (needs the executable, i.e. the physics library).
if(TARGET hf-plant)
  foreach(case cli bad_scenario open_loop wind_gust realtime realtime_closed_loop lockstep timeout)
    add_test(NAME test_plant_app__${case}
             COMMAND ${HF_TEST_PY} ${here}/test_plant_app.py $<TARGET_FILE:hf-plant> ${case})
    set_tests_properties(test_plant_app__${case} PROPERTIES
                         ENVIRONMENT "PYTHONPATH=${HF_LCM_PYTHON_DIR}" TIMEOUT 300)
  endforeach()
endif()

# hf-plant's CAN drive emulation (--can on the AF_UNIX test bus) and its LCM reliability options
# (--cmd-timeout, --drop-meas): test_plant_reliability.py, one case per test.
if(TARGET hf-plant)
  foreach(pair "cli_flags_checked:cli" "drop_meas_drops_the_seeded_measurements:drop_meas"
               "cmd_timeout_ramps_to_zero_and_resumes:cmd_timeout"
               "cmd_timeout_ramps_to_zero_in_real_time:cmd_timeout_realtime"
               "can_drives_refuse_bad_frames_and_ramp_on_watchdog:can_lockstep"
               "can_drives_apply_frames_as_they_come_in_real_time:can_realtime")
    string(REPLACE ":" ";" pair "${pair}")
    list(GET pair 0 name)
    list(GET pair 1 case)
    add_test(NAME test_plant_reliability__${name}
             COMMAND ${HF_TEST_PY} ${here}/test_plant_reliability.py $<TARGET_FILE:hf-plant> ${case})
    set_tests_properties(test_plant_reliability__${name} PROPERTIES
                         ENVIRONMENT "PYTHONPATH=${HF_LCM_PYTHON_DIR}" TIMEOUT 300)
  endforeach()
endif()
