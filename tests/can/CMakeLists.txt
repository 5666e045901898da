# tests/can: the CAN protocol (can/, docs/can.md).
#  - test_can_codec (CMocka): CRC vectors, round trips, Invalid / range encoding, rejection, counter.
#  - test_can_dbc (Python, cantools): frames the C codec writes (hf_can_dump, candump -L lines)
#    decoded with can/holdfast.dbc loaded strict, every signal compared, every counter and CRC
#    checked by an independent Python CRC; the codec's signal table against the DBC; the DBC
#    against can/gen_dbc.py.
#  - test_can__cortex_m4f_object: the codec compiles for Cortex-M4F with the project's warnings
#    and needs no library symbol (no heap, stdio, libm, soft double).
if(NOT TARGET hf_can)
  return()
endif()
set(here ${CMAKE_CURRENT_SOURCE_DIR})
hf_add_unit_test(${here}/test_can_codec.c "hf_can")

add_executable(hf_can_dump hf_can_dump.c)
target_link_libraries(hf_can_dump PRIVATE hf_can)
hf_target_warnings(hf_can_dump)

if(HF_PYTHON AND NOT CMAKE_CROSSCOMPILING)
  add_test(NAME test_can_dbc
           COMMAND ${HF_PYTHON} -m pytest -q -p no:cacheprovider ${here}/test_can_dbc.py)
  set_tests_properties(test_can_dbc PROPERTIES TIMEOUT 300
      ENVIRONMENT "HF_CAN_DUMP=$<TARGET_FILE:hf_can_dump>;HF_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  add_test(NAME test_can_busload COMMAND ${HF_PYTHON} ${here}/test_can_busload.py)
  set_tests_properties(test_can_busload PROPERTIES TIMEOUT 120
      ENVIRONMENT "HF_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()

find_program(HF_ARM_GCC arm-none-eabi-gcc)
find_program(HF_ARM_NM arm-none-eabi-nm)
if(HF_ARM_GCC AND HF_ARM_NM AND NOT CMAKE_CROSSCOMPILING)
  add_test(NAME test_can__cortex_m4f_object
           COMMAND sh ${here}/check_cortex.sh ${HF_ARM_GCC} ${HF_ARM_NM}
                   ${PROJECT_SOURCE_DIR}/can/hf_can_codec.c ${CMAKE_CURRENT_BINARY_DIR}
                   ${HF_C_WARNINGS})
  set_tests_properties(test_can__cortex_m4f_object PROPERTIES TIMEOUT 120)
endif()
