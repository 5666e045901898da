# firmware/app: executables. hf-core: the core as a command-line tool (JSON out).
file(GLOB HF_CORE_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hf_core*.c)
if(HF_CORE_CLI_SOURCES)
  add_executable(hf-core ${HF_CORE_CLI_SOURCES})
  target_compile_definitions(hf-core PRIVATE _POSIX_C_SOURCE=200809L)
  target_link_libraries(hf-core PRIVATE hf_port hf_core)
  hf_target_warnings(hf-core)
endif()

# hf-controller: the controller process on LCM (docs/controller.md). Needs hf_lcm_bridge, which
# is defined at the end of the top-level directory (firmware/port/CMakeLists.txt), so this is
# too (scheduled after it); built only where LCM is found. HF_CONTROLLER_APP_SOURCES is also used by tests/controller_app.
set(HF_CONTROLLER_APP_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/hf_controller_main.c
                              ${CMAKE_CURRENT_SOURCE_DIR}/hf_controller_app.c
    CACHE INTERNAL "hf-controller sources")
function(hf_app_add_controller)
  if(NOT TARGET hf_lcm_bridge)
    message(STATUS "hf-controller: no LCM bridge (LCM not found), not building hf-controller")
    return()
  endif()
  add_executable(hf-controller ${HF_CONTROLLER_APP_SOURCES})
  target_compile_definitions(hf-controller PRIVATE _POSIX_C_SOURCE=200809L)
  target_include_directories(hf-controller PRIVATE ${CMAKE_CURRENT_FUNCTION_LIST_DIR})
  target_link_libraries(hf-controller PRIVATE hf_lcm_bridge hf_rt hf_port hf_core m)
  set_target_properties(hf-controller PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                                                 ${CMAKE_BINARY_DIR}/firmware/app)
  hf_target_warnings(hf-controller)
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL hf_app_add_controller)
