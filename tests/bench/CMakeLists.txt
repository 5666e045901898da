# Benchmark programs (HF_BUILD_BENCH=ON; the host-release preset sets it). Protocol: README.md.
#
#   bench_<x>.c    -> two programs: bench_<x> (double core, hf_core_f64) and bench_<x>_f32
#                     (float core, hf_core_f32). Use HF_REAL_IS_FLOAT / HF_BENCH_REAL in the source
#                     to name cases and to keep real-independent cases in one variant only.
#   bench_<x>.cpp  -> one program bench_<x> (C++17, double core).
#   bench_<x>.cmake (optional, next to the source) is include()d after the program(s) are
#                     created, with HF_BENCH_TARGETS = the target names: add libraries there
#                     (e.g. target_link_libraries(${t} PRIVATE hf_plant_model)) without editing this
#                     file, or set(HF_BENCH_DISABLE ON) when this configuration cannot build it
#                     (the programs are then left out of hf_bench_all and of the run).
#
# Every program links hf_bench_baselines (GSL, NLopt) and the chosen core; the programs whose
# core variant is the one hf_port is built on also link hf_port (HF_BENCH_HAVE_PORT=1). The list of programs
# is written to <build>/tests/bench/programs.txt for tools/bench.
find_package(GSL REQUIRED)
find_package(NLopt CONFIG REQUIRED)

add_library(hf_bench_baselines STATIC baselines.c)
target_include_directories(hf_bench_baselines PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hf_bench_baselines PUBLIC GSL::gsl NLopt::nlopt m)
hf_target_warnings(hf_bench_baselines)

set(HF_BENCH_ALL_TARGETS "")

function(hf_add_bench_program tgt src core)
  add_executable(${tgt} ${src})
  target_link_libraries(${tgt} PRIVATE ${core} hf_bench_baselines m)
  # hf_port is built on hf_core: only a program with the same core variant may link it.
  if(TARGET hf_port AND ((core STREQUAL "hf_core_f64" AND HF_REAL_DOUBLE) OR
                         (core STREQUAL "hf_core_f32" AND NOT HF_REAL_DOUBLE)))
    target_link_libraries(${tgt} PRIVATE hf_port)
    target_compile_definitions(${tgt} PRIVATE HF_BENCH_HAVE_PORT=1)
  else()
    target_compile_definitions(${tgt} PRIVATE HF_BENCH_HAVE_PORT=0)
  endif()
  target_compile_definitions(${tgt} PRIVATE HF_BENCH_PROGRAM="${tgt}" HF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                            _POSIX_C_SOURCE=200809L)
  target_include_directories(${tgt} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests/support)
  hf_target_warnings(${tgt})
endfunction()

if(NOT CMAKE_BUILD_TYPE STREQUAL "Release")
  message(STATUS "tests/bench: CMAKE_BUILD_TYPE is '${CMAKE_BUILD_TYPE}'; the figures are only "
                 "meaningful in Release (preset host-release, which tools/bench uses)")
endif()

file(GLOB HF_BENCH_C_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.c)
file(GLOB HF_BENCH_CXX_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)

foreach(src ${HF_BENCH_C_SOURCES} ${HF_BENCH_CXX_SOURCES})
  get_filename_component(base ${src} NAME_WE)
  get_filename_component(ext ${src} EXT)
  if(ext STREQUAL ".c")
    hf_add_bench_program(${base} ${src} hf_core_f64)
    hf_add_bench_program(${base}_f32 ${src} hf_core_f32)
    set(HF_BENCH_TARGETS ${base} ${base}_f32)
  else()
    hf_add_bench_program(${base} ${src} hf_core_f64)
    set(HF_BENCH_TARGETS ${base})
  endif()
  set(HF_BENCH_DISABLE OFF)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${base}.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${base}.cmake)
  endif()
  if(HF_BENCH_DISABLE)
    # The .cmake file said this configuration cannot build it (e.g. HF_BUILD_PLANT=OFF).
    message(STATUS "tests/bench: ${base} disabled in this configuration")
    set_target_properties(${HF_BENCH_TARGETS} PROPERTIES EXCLUDE_FROM_ALL ON)
    continue()
  endif()
  list(APPEND HF_BENCH_ALL_TARGETS ${HF_BENCH_TARGETS})
endforeach()

# The cases' correctness checks are also CTest tests (when tests are built with the bench).
if(HF_BUILD_TESTS)
  foreach(t ${HF_BENCH_ALL_TARGETS})
    add_test(NAME ${t}_checks COMMAND ${t} --check-all)
    set_tests_properties(${t}_checks PROPERTIES TIMEOUT 300)
  endforeach()
endif()

# tools/bench builds this one target and reads programs.txt (one absolute path per line).
add_custom_target(hf_bench_all)
set(HF_BENCH_LIST_CONTENT "")
foreach(t ${HF_BENCH_ALL_TARGETS})
  add_dependencies(hf_bench_all ${t})
  string(APPEND HF_BENCH_LIST_CONTENT "$<TARGET_FILE:${t}>\n")
endforeach()
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/programs.txt CONTENT "${HF_BENCH_LIST_CONTENT}")
