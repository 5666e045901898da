# tests/reliability: hf-controller against hf-plant with lost data (docs/safety.md). The
# controller-outage runs (SIGKILL, restart after 5 s and 30 s, real time) take minutes of wall
# time and are a documented script instead: tests/reliability/outage.py. mission_kept_across_restart
# (about 100 s wall, real time): hf-controller --state-file. heading_frozen_still:
# the compass frozen (scenario sensor_freeze) on a vessel at rest, the controller's still rule.
if(NOT TARGET hf_lcm_c OR NOT TARGET hf-plant)
  return()
endif()
set(here ${CMAKE_CURRENT_SOURCE_DIR})
foreach(case meas_drop_10pct mission_kept_across_restart heading_frozen_still)
  add_test(NAME test_reliability__${case}
           COMMAND ${HF_PYTHON} ${here}/test_reliability.py $<TARGET_FILE:hf-controller>
                   $<TARGET_FILE:hf-plant> ${case})
  set_tests_properties(test_reliability__${case} PROPERTIES
                       ENVIRONMENT "PYTHONPATH=${HF_LCM_PYTHON_DIR}" TIMEOUT 1800)
endforeach()
