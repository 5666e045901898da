# firmware/app: executables. hf-core: the core as a command-line tool (JSON out).
file(GLOB HF_CORE_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hf_core*.c)
if(HF_CORE_CLI_SOURCES)
  add_executable(hf-core ${HF_CORE_CLI_SOURCES})
  target_compile_definitions(hf-core PRIVATE _POSIX_C_SOURCE=200809L)
  target_link_libraries(hf-core PRIVATE hf_port hf_core)
  hf_target_warnings(hf-core)
endif()
