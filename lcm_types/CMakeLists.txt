# lcm_types: the .lcm messages (package holdfast), generated at build time with lcm-gen into
#   ${CMAKE_BINARY_DIR}/lcm_gen/c        C sources + headers     -> library hf_lcm_c
#   ${CMAKE_BINARY_DIR}/lcm_gen/cpp      C++ headers holdfast/*  -> INTERFACE target hf_lcm_cpp
#   ${CMAKE_BINARY_DIR}/python/holdfast  Python package          -> HF_LCM_PYTHON_DIR (PYTHONPATH)
#   ${CMAKE_BINARY_DIR}/java/holdfast_lcm.jar (when javac and jar exist) for lcm-spy.
# The root CMakeLists finds LCM (cmake/FindHfLcm.cmake) and adds this folder when it is found, for
# the host and for the aarch64 cross build: lcm-gen is the host's, the C library is compiled for
# the target and links the target's liblcm (imported target `lcm`). See docs/lcm.md.
if(NOT HfLcm_FOUND)
  list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
  find_package(HfLcm REQUIRED)
endif()

file(GLOB HF_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)
list(SORT HF_LCM_FILES)
set(HF_LCM_PACKAGE holdfast)
set(gen ${CMAKE_BINARY_DIR}/lcm_gen)
set(HF_LCM_PYTHON_DIR ${CMAKE_BINARY_DIR}/python CACHE INTERNAL "PYTHONPATH for the holdfast LCM types")

set(c_src "")
set(c_hdr "")
set(cpp_hdr "")
set(py_src ${HF_LCM_PYTHON_DIR}/${HF_LCM_PACKAGE}/__init__.py)
set(java_src "")
set(type_names "")
foreach(f ${HF_LCM_FILES})
  get_filename_component(t ${f} NAME_WE)
  list(APPEND type_names ${t})
  list(APPEND c_src ${gen}/c/${HF_LCM_PACKAGE}_${t}.c)
  list(APPEND c_hdr ${gen}/c/${HF_LCM_PACKAGE}_${t}.h)
  list(APPEND cpp_hdr ${gen}/cpp/${HF_LCM_PACKAGE}/${t}.hpp)
  list(APPEND py_src ${HF_LCM_PYTHON_DIR}/${HF_LCM_PACKAGE}/${t}.py)
  list(APPEND java_src ${gen}/java/${HF_LCM_PACKAGE}/${t}.java)
endforeach()
set(HF_LCM_TYPE_NAMES ${type_names} CACHE INTERNAL "holdfast LCM type names")
set(HF_LCM_FILES ${HF_LCM_FILES} CACHE INTERNAL "holdfast .lcm files")

# One lcm-gen run per language keeps the outputs of a language consistent with each other.
add_custom_command(
  OUTPUT ${c_src} ${c_hdr}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen}/c
  COMMAND ${HF_LCM_GEN} -c --c-cpath ${gen}/c --c-hpath ${gen}/c ${HF_LCM_FILES}
  DEPENDS ${HF_LCM_FILES} VERBATIM COMMENT "lcm-gen: C types")
add_custom_command(
  OUTPUT ${cpp_hdr}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen}/cpp
  COMMAND ${HF_LCM_GEN} -x --cpp-hpath ${gen}/cpp ${HF_LCM_FILES}
  DEPENDS ${HF_LCM_FILES} VERBATIM COMMENT "lcm-gen: C++ types")
add_custom_command(
  OUTPUT ${py_src}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${HF_LCM_PYTHON_DIR}
  COMMAND ${HF_LCM_GEN} -p --ppath ${HF_LCM_PYTHON_DIR} ${HF_LCM_FILES}
  DEPENDS ${HF_LCM_FILES} VERBATIM COMMENT "lcm-gen: Python types")
add_custom_target(hf_lcm_gen ALL DEPENDS ${c_src} ${c_hdr} ${cpp_hdr} ${py_src})

# C: generated code is not held to the project's warning set (it is lcm-gen's, not ours); its
# include dir is SYSTEM so our own -Werror code can include it. Encode/decode of these types
# never allocate (fixed-size arrays only, checked by tests/plant_app/test_lcm_types).
add_library(hf_lcm_c STATIC ${c_src} ${c_hdr})
target_include_directories(hf_lcm_c SYSTEM PUBLIC ${gen}/c)
target_include_directories(hf_lcm_c PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}) # hf_lcm_channels.h
target_link_libraries(hf_lcm_c PUBLIC lcm)
set_target_properties(hf_lcm_c PROPERTIES POSITION_INDEPENDENT_CODE ON)

# C++: header-only.
add_library(hf_lcm_cpp INTERFACE)
target_include_directories(hf_lcm_cpp SYSTEM INTERFACE ${gen}/cpp)
target_include_directories(hf_lcm_cpp INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hf_lcm_cpp INTERFACE lcm)
add_dependencies(hf_lcm_cpp hf_lcm_gen)

# Java jar of the types for lcm-spy (optional).
find_package(Java COMPONENTS Development QUIET)
if(Java_FOUND AND HF_LCM_JAR)
  set(HF_LCM_TYPES_JAR ${CMAKE_BINARY_DIR}/java/holdfast_lcm.jar CACHE INTERNAL "jar of the holdfast LCM types")
  add_custom_command(
    OUTPUT ${HF_LCM_TYPES_JAR}
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${gen}/java ${gen}/classes
    COMMAND ${CMAKE_COMMAND} -E make_directory ${gen}/java ${gen}/classes ${CMAKE_BINARY_DIR}/java
    COMMAND ${HF_LCM_GEN} -j --jpath ${gen}/java ${HF_LCM_FILES}
    COMMAND ${Java_JAVAC_EXECUTABLE} -nowarn -cp ${HF_LCM_JAR} -d ${gen}/classes ${java_src}
    COMMAND ${Java_JAR_EXECUTABLE} cf ${HF_LCM_TYPES_JAR} -C ${gen}/classes .
    DEPENDS ${HF_LCM_FILES} VERBATIM COMMENT "lcm-gen + javac: holdfast_lcm.jar")
  add_custom_target(hf_lcm_java ALL DEPENDS ${HF_LCM_TYPES_JAR})
  message(STATUS "holdfast LCM: Java jar ${HF_LCM_TYPES_JAR}")
else()
  set(HF_LCM_TYPES_JAR "" CACHE INTERNAL "jar of the holdfast LCM types")
  message(STATUS "holdfast LCM: no JDK (javac/jar) or no lcm.jar, skipping the Java jar")
endif()
