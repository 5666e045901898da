# tests/sim: the closed-loop simulation tools (tools/hfsim, tools/sim). Unit tests of the
# statistics wherever the venv Python is known (host builds); the closed-loop scenario tests
# only where hf-plant and hf-controller are built.
if(NOT HF_PYTHON OR CMAKE_CROSSCOMPILING)
  return()
endif()
set(here ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME test_sim__statistics COMMAND ${HF_PYTHON} ${here}/test_stats.py)
set_tests_properties(test_sim__statistics PROPERTIES TIMEOUT 120)

# tools/sim itself: command checks on synthetic logs, ELF detection, command line; the
# pipeline case runs two short scenarios in parallel network namespaces against the stub
# controller (tests/sim/stub_controller.py), so it needs hf-plant and the Python types.
if(TARGET hf-plant AND HF_LCM_PYTHON_DIR)
  foreach(case checks elf cli pipeline)
    add_test(NAME test_sim__tool_${case}
             COMMAND ${HF_PYTHON} ${here}/test_sim_tool.py ${case} ${CMAKE_BINARY_DIR})
    set_tests_properties(test_sim__tool_${case} PROPERTIES
                         ENVIRONMENT "PYTHONPATH=${HF_LCM_PYTHON_DIR}" TIMEOUT 600)
  endforeach()
endif()
