# firmware/port: the Linux edges (config files, clock, transports). C99 + POSIX.
# hf_port: the file readers (TOML subset, vessel loader) and their status type. Sources are listed,
# not globbed, so that other port libraries in this folder keep their own targets.
add_library(hf_port STATIC
    ${CMAKE_CURRENT_SOURCE_DIR}/hf_port_status.c
    ${CMAKE_CURRENT_SOURCE_DIR}/hf_toml.c
    ${CMAKE_CURRENT_SOURCE_DIR}/hf_vessel_load.c)
target_compile_definitions(hf_port PRIVATE _POSIX_C_SOURCE=200809L)
hf_target_warnings(hf_port)
target_include_directories(hf_port PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hf_port PUBLIC hf_core)
