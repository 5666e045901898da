# firmware/core: portable C99, no heap, no OS, no I/O. Every *.c here is part of the core.
# Two variants are always built so that float and double can be compared in one build
# (tests, benchmarks); `hf_core` is the one selected by HF_REAL_DOUBLE.
file(GLOB HF_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)

function(hf_add_core name real_is_float)
  add_library(${name} STATIC ${HF_CORE_SOURCES})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  if(real_is_float)
    target_compile_definitions(${name} PUBLIC HF_REAL_IS_FLOAT=1)
  else()
    target_compile_definitions(${name} PUBLIC HF_REAL_IS_FLOAT=0)
  endif()
  # Freestanding discipline: no errno from libm, no builtin printf/malloc assumptions.
  target_compile_options(${name} PRIVATE -fno-math-errno -ffunction-sections -fdata-sections)
  # Stack-usage call graphs for tools/bench's memory report (bench and cortex builds only:
  # clang-tidy over the host build's compile_commands.json does not know -fcallgraph-info).
  if(CMAKE_C_COMPILER_ID STREQUAL "GNU" AND (HF_BUILD_BENCH OR HF_CORE_ONLY))
    target_compile_options(${name} PRIVATE -fstack-usage -fcallgraph-info=su)
  endif()
  hf_target_warnings(${name})
  target_link_libraries(${name} PUBLIC m)
endfunction()

hf_add_core(hf_core_f64 OFF)
hf_add_core(hf_core_f32 ON)
if(HF_REAL_DOUBLE)
  add_library(hf_core ALIAS hf_core_f64)
else()
  add_library(hf_core ALIAS hf_core_f32)
endif()
