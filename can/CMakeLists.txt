# can/: the holdfast thruster CAN protocol (docs/can.md). holdfast.dbc is the contract; the C99
# codec packs and unpacks its frames (no heap, no OS header, float only) for the controller, the
# plant's drive emulation and drive firmware. tests/can checks the codec against the DBC.
add_library(hf_can STATIC hf_can_codec.c)
target_include_directories(hf_can PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
hf_target_warnings(hf_can)
