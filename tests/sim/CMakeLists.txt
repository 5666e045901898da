# tests/sim: the closed-loop simulation tools (tools/hfsim, tools/sim). Unit tests of the
# statistics wherever the venv Python is known (host builds); the closed-loop scenario tests
# only where hf-plant and hf-controller are built.
if(NOT HF_PYTHON OR CMAKE_CROSSCOMPILING)
  return()
endif()
set(here ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME test_sim__statistics COMMAND ${HF_PYTHON} ${here}/test_stats.py)
set_tests_properties(test_sim__statistics PROPERTIES TIMEOUT 120)
