# FindHfLcm: locate LCM 1.5.3 from the PyPI wheels, without hand setup.
#
# Two prefixes (each the root of an unpacked wheel: lib/liblcm.so, include/lcm, bin/lcm-gen,
# share/java/lcm.jar, lib/lcm/cmake/lcmConfig.cmake):
#
# HF_LCM_PREFIX: the HOST wheel inside the holdfast venv (its site-packages dir). lcm-gen, the
#   Python module and lcm.jar always come from here, also in a cross build (lcm-gen runs on the
#   build machine). Search order:
#   1. -DHF_LCM_PREFIX=... on the cmake command line (cache),
#   2. the HF_LCM_PREFIX environment variable (exported by tools/common.sh),
#   3. asking the venv's Python where the `lcm` module lives (HF_PYTHON, default
#      /var/cache/holdfast/venv/bin/python).
#
# HF_LCM_PREFIX_AARCH64 (aarch64 cross builds only): the aarch64 wheel unpacked by tools/setup,
#   whose liblcm and headers the target programs use. Search order:
#   1. -DHF_LCM_PREFIX_AARCH64=... (cache),
#   2. the HF_LCM_PREFIX_AARCH64 environment variable (tools/common.sh),
#   3. $HF_CACHE/lcm-1.5.3-aarch64 (HF_CACHE from the environment, default /var/cache/holdfast).
#   The library's ELF machine is checked, so a host liblcm is refused with a clear message.
#
# Provides: imported target `lcm` (shared liblcm of the TARGET; executables get its directory in
# their build RPATH), HF_LCM_GEN (host lcm-gen), HF_LCM_JAR (lcm.jar, may be empty),
# HF_LCM_PREFIX, HF_LCM_TARGET_PREFIX (the prefix `lcm` comes from), HF_LCM_LIBDIR (its lib/),
# HfLcm_FOUND.
set(HF_PYTHON "/var/cache/holdfast/venv/bin/python" CACHE FILEPATH "holdfast venv Python")

if(NOT HF_LCM_PREFIX AND DEFINED ENV{HF_LCM_PREFIX} AND NOT "$ENV{HF_LCM_PREFIX}" STREQUAL "")
  set(HF_LCM_PREFIX "$ENV{HF_LCM_PREFIX}")
endif()
if(NOT HF_LCM_PREFIX AND EXISTS "${HF_PYTHON}")
  execute_process(
    COMMAND "${HF_PYTHON}" -c "import lcm, os; print(os.path.dirname(os.path.dirname(lcm.__file__)))"
    OUTPUT_VARIABLE _hf_lcm_prefix OUTPUT_STRIP_TRAILING_WHITESPACE
    RESULT_VARIABLE _hf_lcm_rc ERROR_QUIET)
  if(_hf_lcm_rc EQUAL 0)
    set(HF_LCM_PREFIX "${_hf_lcm_prefix}")
  endif()
endif()
set(HF_LCM_PREFIX "${HF_LCM_PREFIX}" CACHE PATH "site-packages dir of the host LCM wheel" FORCE)

set(_hf_lcm_machine_ok TRUE)
if(CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR STREQUAL "aarch64")
  if(NOT HF_LCM_PREFIX_AARCH64 AND DEFINED ENV{HF_LCM_PREFIX_AARCH64}
     AND NOT "$ENV{HF_LCM_PREFIX_AARCH64}" STREQUAL "")
    set(HF_LCM_PREFIX_AARCH64 "$ENV{HF_LCM_PREFIX_AARCH64}")
  endif()
  if(NOT HF_LCM_PREFIX_AARCH64)
    set(_hf_cache "/var/cache/holdfast")
    if(DEFINED ENV{HF_CACHE} AND NOT "$ENV{HF_CACHE}" STREQUAL "")
      set(_hf_cache "$ENV{HF_CACHE}")
    endif()
    set(HF_LCM_PREFIX_AARCH64 "${_hf_cache}/lcm-1.5.3-aarch64")
  endif()
  set(HF_LCM_PREFIX_AARCH64 "${HF_LCM_PREFIX_AARCH64}" CACHE PATH
      "root of the unpacked aarch64 LCM wheel (tools/setup)" FORCE)
  set(HF_LCM_TARGET_PREFIX "${HF_LCM_PREFIX_AARCH64}")
  # e_machine (ELF offset 18, little endian): 0xb7 = EM_AARCH64.
  set(_hf_lcm_so "${HF_LCM_TARGET_PREFIX}/lib/liblcm.so.1")
  if(EXISTS "${_hf_lcm_so}")
    file(READ "${_hf_lcm_so}" _hf_lcm_em OFFSET 18 LIMIT 2 HEX)
    if(NOT _hf_lcm_em STREQUAL "b700")
      set(_hf_lcm_machine_ok FALSE)
      message(WARNING "HfLcm: ${_hf_lcm_so} is not an aarch64 library (ELF machine ${_hf_lcm_em})")
    endif()
  endif()
elseif(CMAKE_CROSSCOMPILING)
  # No LCM for other cross targets (cortex-m4f builds the core only).
  set(HF_LCM_TARGET_PREFIX "")
else()
  set(HF_LCM_TARGET_PREFIX "${HF_LCM_PREFIX}")
endif()

if(HF_LCM_TARGET_PREFIX AND _hf_lcm_machine_ok)
  find_package(lcm 1.5 CONFIG QUIET PATHS "${HF_LCM_TARGET_PREFIX}/lib/lcm/cmake" NO_DEFAULT_PATH)
endif()
# The host lcm-gen, also when cross compiling (the toolchain file sets PROGRAM mode NEVER).
find_program(HF_LCM_GEN lcm-gen PATHS "${HF_LCM_PREFIX}/bin" NO_DEFAULT_PATH)
find_file(HF_LCM_JAR lcm.jar PATHS "${HF_LCM_PREFIX}/share/java" NO_DEFAULT_PATH)
set(HF_LCM_LIBDIR "${HF_LCM_TARGET_PREFIX}/lib")

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(HfLcm
  REQUIRED_VARS HF_LCM_TARGET_PREFIX HF_LCM_PREFIX HF_LCM_GEN lcm_DIR
  VERSION_VAR LCM_VERSION
  FAIL_MESSAGE "LCM not found: run tools/setup (venv with lcm==1.5.3, for aarch64 also the unpacked aarch64 wheel) or pass -DHF_LCM_PREFIX=<site-packages> [-DHF_LCM_PREFIX_AARCH64=<unpacked aarch64 wheel>]")
