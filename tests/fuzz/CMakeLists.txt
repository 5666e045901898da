# tests/fuzz: libFuzzer harnesses (docs/fuzzing.md). Built only by the "fuzz" preset
# (clang, HF_FUZZ=ON, every library instrumented with -fsanitize=fuzzer-no-link plus ASan and
# UBSan from HF_SANITIZE); every other build, the gcc ones included, skips this folder. No CTest
# tests: tools/fuzz runs the harnesses (--smoke bounded, --long for the campaign).
#   fuzz_ctlapp           hf-controller's LCM input: bridge decode + hf_ctlapp_rx / _tick
#   fuzz_vessel_toml      the firmware's vessel reader: hf_toml_parse + hf_vessel_from_toml
#   fuzz_plant_vessel     the plant's vessel readers: load_vessel_file + load_vessel_data
#   fuzz_plant_scenario   the plant's scenario reader: hfapp::load_scenario
#   fuzz_can              the CAN codec: hf_can_unpack_* + hf_can_seq_check
#   fuzz_controller_step  hf_controller_step with arbitrary inputs (double core)
#   fuzz_controller_step_f32  the same on the float core (the aarch64 / Cortex-M build)
#   fuzz_seedgen          writes the generated seeds of corpus/ (tools/fuzz --seeds)
option(HF_FUZZ "build the libFuzzer harnesses of tests/fuzz (clang only: the fuzz preset)" OFF)
if(NOT HF_FUZZ)
  return()
endif()
if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang" OR NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "HF_FUZZ needs clang for C and C++ (cmake --preset fuzz)")
endif()
set(here ${CMAKE_CURRENT_SOURCE_DIR})

function(hf_fuzz_target name)
  cmake_parse_arguments(A "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_FUNCTION_LIST_DIR})
  target_compile_definitions(${name} PRIVATE HF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             _POSIX_C_SOURCE=200809L)
  target_link_libraries(${name} PRIVATE ${A_LIBS} m)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  hf_target_warnings(${name})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  set_property(GLOBAL APPEND PROPERTY HF_FUZZ_TARGETS ${name})
endfunction()

hf_fuzz_target(fuzz_vessel_toml SOURCES ${here}/fuzz_vessel_toml.c LIBS hf_port hf_core)
hf_fuzz_target(fuzz_can SOURCES ${here}/fuzz_can.c LIBS hf_can)
hf_fuzz_target(fuzz_controller_step SOURCES ${here}/fuzz_controller_step.c LIBS hf_port hf_core)

# The float core with a private float build of the vessel loader (hf_port is built for hf_core).
add_library(hf_fuzz_port_f32 STATIC ${PROJECT_SOURCE_DIR}/firmware/port/hf_port_status.c
                                    ${PROJECT_SOURCE_DIR}/firmware/port/hf_toml.c
                                    ${PROJECT_SOURCE_DIR}/firmware/port/hf_vessel_load.c)
target_compile_definitions(hf_fuzz_port_f32 PRIVATE _POSIX_C_SOURCE=200809L)
target_include_directories(hf_fuzz_port_f32 PUBLIC ${PROJECT_SOURCE_DIR}/firmware/port)
target_link_libraries(hf_fuzz_port_f32 PUBLIC hf_core_f32)
hf_target_warnings(hf_fuzz_port_f32)
hf_fuzz_target(fuzz_controller_step_f32 SOURCES ${here}/fuzz_controller_step.c
               LIBS hf_fuzz_port_f32 hf_core_f32)

if(TARGET hf_plant_config)
  hf_fuzz_target(fuzz_plant_vessel SOURCES ${here}/fuzz_plant_vessel.cpp LIBS hf_plant_model)
endif()
if(TARGET hf_plant_app)
  hf_fuzz_target(fuzz_plant_scenario SOURCES ${here}/fuzz_plant_scenario.cpp LIBS hf_plant_app)
endif()

# hf_lcm_bridge and the generated C types are defined at the end of the top-level directory.
function(hf_fuzz_add_lcm)
  set(d ${CMAKE_CURRENT_FUNCTION_LIST_DIR})
  if(NOT TARGET hf_lcm_bridge)
    message(STATUS "tests/fuzz: no LCM bridge, fuzz_ctlapp not built")
    return()
  endif()
  hf_fuzz_target(fuzz_ctlapp SOURCES ${d}/fuzz_ctlapp.c
                 ${PROJECT_SOURCE_DIR}/firmware/app/hf_controller_app.c
                 LIBS hf_lcm_bridge hf_port hf_core)
  target_include_directories(fuzz_ctlapp PRIVATE ${PROJECT_SOURCE_DIR}/firmware/app)
  add_executable(fuzz_seedgen ${d}/fuzz_seedgen.c)
  target_compile_definitions(fuzz_seedgen PRIVATE HF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                  _POSIX_C_SOURCE=200809L)
  target_include_directories(fuzz_seedgen PRIVATE ${d})
  target_link_libraries(fuzz_seedgen PRIVATE hf_lcm_c hf_can hf_port hf_core m)
  hf_target_warnings(fuzz_seedgen)
  set_target_properties(fuzz_seedgen PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  get_property(t GLOBAL PROPERTY HF_FUZZ_TARGETS)
  add_custom_target(hf_fuzz DEPENDS ${t} fuzz_seedgen)
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL hf_fuzz_add_lcm)

# Throughput (docs/fuzzing.md, "Throughput"). libFuzzer's compare tracing (trace-cmp) on the
# numerical core - the EKF, the allocation's Newton iterations, the matrix loops - cost 60 % of
# the time of the controller harnesses and guides nothing there (loop bounds and float tests);
# the core keeps edge coverage. The CRC's bit loop (8 compares per bit of every frame) is left
# out of coverage altogether: it has no input-dependent control flow worth steering to.
foreach(t hf_core_f64 hf_core_f32)
  if(TARGET ${t})
    target_compile_options(${t} PRIVATE -fno-sanitize-coverage=trace-cmp)
  endif()
endforeach()
target_compile_options(hf_can PRIVATE -fsanitize-coverage-ignorelist=${here}/coverage_ignore.txt)
