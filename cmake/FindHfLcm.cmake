# FindHfLcm: locate LCM 1.5.3 from the PyPI wheel inside the holdfast venv, without hand setup.
#
# Search order for the wheel's prefix (its site-packages dir, holding lib/liblcm.so, include/lcm,
# bin/lcm-gen, share/java/lcm.jar and lib/lcm/cmake/lcmConfig.cmake):
#   1. -DHF_LCM_PREFIX=... on the cmake command line (cache),
#   2. the HF_LCM_PREFIX environment variable (exported by tools/common.sh),
#   3. asking the venv's Python where the `lcm` module lives (HF_PYTHON, default
#      /var/cache/holdfast/venv/bin/python).
#
# Provides: imported target `lcm` (shared liblcm; executables get its directory in their build
# RPATH), HF_LCM_GEN (lcm-gen), HF_LCM_JAR (lcm.jar, may be empty), HF_LCM_PREFIX, HF_LCM_LIBDIR,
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
set(HF_LCM_PREFIX "${HF_LCM_PREFIX}" CACHE PATH "site-packages dir of the LCM wheel" FORCE)

find_package(lcm 1.5 CONFIG QUIET PATHS "${HF_LCM_PREFIX}/lib/lcm/cmake" NO_DEFAULT_PATH)
find_program(HF_LCM_GEN lcm-gen PATHS "${HF_LCM_PREFIX}/bin" NO_DEFAULT_PATH)
find_file(HF_LCM_JAR lcm.jar PATHS "${HF_LCM_PREFIX}/share/java" NO_DEFAULT_PATH)
set(HF_LCM_LIBDIR "${HF_LCM_PREFIX}/lib")

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(HfLcm
  REQUIRED_VARS HF_LCM_PREFIX HF_LCM_GEN lcm_DIR
  VERSION_VAR LCM_VERSION
  FAIL_MESSAGE "LCM not found: run tools/setup (venv with lcm==1.5.3) or pass -DHF_LCM_PREFIX=<site-packages>")
