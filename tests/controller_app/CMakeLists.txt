# tests/controller_app: hf-controller (firmware/app/hf_controller_*.c) and its LCM bridge
# (firmware/port/hf_lcm_bridge.c): codec and app logic without sockets (CMocka), and the process
# end to end over LCM in a private network namespace (Python), including the heap-call count of
# the steady-state loop. Only where the LCM types are built (they imply hf-controller).
if(NOT TARGET hf_lcm_c)
  return()
endif()
set(here ${CMAKE_CURRENT_SOURCE_DIR})

function(hf_controller_unit_test name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${CMOCKA_INCLUDE_DIR} ${here}
                                             ${PROJECT_SOURCE_DIR}/firmware/app)
  target_compile_definitions(${name} PRIVATE HF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             _POSIX_C_SOURCE=200809L)
  # hf_lcm_bridge is defined at the end of the top-level directory (firmware/port/CMakeLists.txt)
  target_link_libraries(${name} PRIVATE hf_lcm_bridge hf_port hf_core ${CMOCKA_LIBRARY} m)
  hf_target_warnings(${name})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "CMOCKA_MESSAGE_OUTPUT=stdout" TIMEOUT 300)
endfunction()
# The codec and app tests compare with double-precision references: double core only.
if(HF_REAL_DOUBLE)
  hf_controller_unit_test(test_lcm_bridge ${here}/test_lcm_bridge.c)
  hf_controller_unit_test(test_controller_app ${here}/test_controller_app.c
                          ${PROJECT_SOURCE_DIR}/firmware/app/hf_controller_app.c)
  # docs/security.md: the default URL (ttl=0), the channel allow-list (memq://), arbitrary
  # values on every channel never exceeding a rating
  hf_controller_unit_test(test_security ${here}/test_security.c
                          ${PROJECT_SOURCE_DIR}/firmware/app/hf_controller_app.c)
endif()
add_executable(test_rt ${here}/test_rt.c)
target_include_directories(test_rt PRIVATE ${CMOCKA_INCLUDE_DIR})
target_compile_definitions(test_rt PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(test_rt PRIVATE hf_rt ${CMOCKA_LIBRARY} m)
hf_target_warnings(test_rt)
add_test(NAME test_rt COMMAND test_rt)
set_tests_properties(test_rt PROPERTIES ENVIRONMENT "CMOCKA_MESSAGE_OUTPUT=stdout")

# hf-controller-heapcount: hf-controller plus a counting malloc/free (heap_counter.c) that sees
# every heap call of the process, liblcm's and glib's included; prints the count over 10^4
# steady-state ticks in its summary. Not with the sanitizers (ASan owns malloc).
set(heapcount "")
if(NOT HF_SANITIZE)
  add_executable(hf-controller-heapcount ${HF_CONTROLLER_APP_SOURCES} ${here}/heap_counter.c)
  target_compile_definitions(hf-controller-heapcount PRIVATE _POSIX_C_SOURCE=200809L
                                                             HF_CTL_HEAP_COUNT=1)
  target_include_directories(hf-controller-heapcount PRIVATE ${PROJECT_SOURCE_DIR}/firmware/app)
  target_link_libraries(hf-controller-heapcount PRIVATE hf_lcm_bridge hf_rt hf_port hf_core m)
  hf_target_warnings(hf-controller-heapcount)
  set(heapcount $<TARGET_FILE:hf-controller-heapcount>)
endif()

# End to end (hf-controller against hf-plant over udpm inside `unshare -n`).
if(TARGET hf-plant)
  set(cases cli bad_vessel lockstep_closed_loop rov_track_lockstep sigterm_stops_thrust refused_set_point
            thruster_fault realtime sigint_realtime)
  # A refused mlockall cannot be provoked under AddressSanitizer: it intercepts mlockall as a
  # no-op that succeeds, so that case runs in the builds without sanitizers only.
  if(NOT HF_SANITIZE)
    list(APPEND cases realtime_not_permitted)
  endif()
  if(heapcount)
    list(APPEND cases heap_steady_state heap_steady_state_realtime)
  endif()
  # A foreign publisher floods every channel hf-controller listens to (bad input of every kind)
  # while it runs the tanker in real time: its loop, its ratings and its counters hold.
  add_test(NAME test_controller_app__foreign_publisher
           COMMAND ${HF_PYTHON} ${here}/test_foreign_publisher.py $<TARGET_FILE:hf-controller>
                   $<TARGET_FILE:hf-plant>)
  set_tests_properties(test_controller_app__foreign_publisher PROPERTIES
                       ENVIRONMENT "PYTHONPATH=${HF_LCM_PYTHON_DIR}" TIMEOUT 300
                       SKIP_RETURN_CODE 77)
  foreach(case ${cases})
    add_test(NAME test_controller_app__${case}
             COMMAND ${HF_PYTHON} ${here}/test_controller_e2e.py $<TARGET_FILE:hf-controller>
                     $<TARGET_FILE:hf-plant> "${heapcount}" ${case})
    set_tests_properties(test_controller_app__${case} PROPERTIES
                         ENVIRONMENT "PYTHONPATH=${HF_LCM_PYTHON_DIR}" TIMEOUT 300
                         SKIP_RETURN_CODE 77)
  endforeach()
endif()
