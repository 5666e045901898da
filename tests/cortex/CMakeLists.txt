# Cortex-M4F: the core as a static library plus a link image that calls the core's entry points,
# so the linker shows what the core really pulls in. tools/test prints its size and checks that no
# heap or stdio symbol is linked.
add_executable(hf_cortex_image hf_cortex_image.c)
target_link_libraries(hf_cortex_image PRIVATE hf_core)
target_link_options(hf_cortex_image PRIVATE -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/hf_cortex_image.map)
hf_target_warnings(hf_cortex_image)
