cmake_minimum_required(VERSION 3.25)
project(mtk VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MTK_BUILD_TESTS "Build the test suite (scripts/test.sh turns it on)" OFF)
option(MTK_BUILD_EXAMPLES "Build the examples" ON)
option(MTK_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer (scripts/test-sanitized.sh)" OFF)
option(MTK_BUILD_PYTHON "Build the Python module (import mtk) when pybind11 is found" ON)
option(MTK_BUILD_FUZZERS "Build the libFuzzer harnesses of tests/fuzz (needs clang; scripts/fuzz.sh)" OFF)

include(GNUInstallDirs)
# Plugins are found next to the install: <prefix>/lib/mtk/plugins.
set(MTK_PLUGIN_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/mtk/plugins")
# Binaries find mtk's libraries beside themselves ($ORIGIN) and nowhere else, built or
# installed: the build tree has the install's layout and its binaries are linked with the
# install's RPATH. (CMake's default build RPATH is padded with ':' to leave room for the
# install path, and an empty element means the current folder: a libz.so.1 among
# downloaded files would run inside mtk. tests/sdk/runpath_test.sh reads every RUNPATH.)
set(CMAKE_BUILD_WITH_INSTALL_RPATH ON)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")

add_compile_options(-Wall -Wextra -Wpedantic -Wno-missing-field-initializers)
# GCC 12 warns falsely about std::string concatenation (GCC bug 105329).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-restrict)
endif()

if(MTK_SANITIZE OR MTK_BUILD_FUZZERS)
  # Any undefined behaviour stops the program, so a test or a fuzzer sees it.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(MTK_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MTK_BUILD_FUZZERS needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

include(cmake/mtk_plugin.cmake)

add_subdirectory(core)
# The libraries plugins share: operations on clips, and rendering.
add_subdirectory(ops)
add_subdirectory(render)
# Every folder under formats/ and plugins/ is a plugin (or a library its plugins share);
# adding one needs no edit here.
mtk_add_plugin_folders(formats)
mtk_add_plugin_folders(plugins)
mtk_generate_builtin_registry()
mtk_check_plugin_independence()
add_subdirectory(core/library)
add_subdirectory(bench)
add_subdirectory(cli)
if(MTK_BUILD_PYTHON)
  # Debian's interpreter, which has NumPy: a python3 earlier on PATH (pyenv) may not.
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  add_subdirectory(python)
endif()

# The SDK: find_package(mtk) with mtk::core, mtk::mtk (every built-in plugin) and mtk_add_plugin().
include(CMakePackageConfigHelpers)
file(STRINGS core/include/mtk/plugin/abi.hpp abi_line REGEX "define MTK_PLUGIN_ABI_VERSION")
string(REGEX MATCH "[0-9]+" MTK_PLUGIN_ABI_VERSION "${abi_line}")
set(MTK_CMAKE_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/mtk")
install(EXPORT mtkTargets NAMESPACE mtk:: DESTINATION ${MTK_CMAKE_INSTALL_DIR})
configure_package_config_file(cmake/mtkConfig.cmake.in "${CMAKE_BINARY_DIR}/mtkConfig.cmake"
  INSTALL_DESTINATION ${MTK_CMAKE_INSTALL_DIR})
write_basic_package_version_file("${CMAKE_BINARY_DIR}/mtkConfigVersion.cmake" COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_BINARY_DIR}/mtkConfig.cmake" "${CMAKE_BINARY_DIR}/mtkConfigVersion.cmake" cmake/mtkPlugin.cmake
  DESTINATION ${MTK_CMAKE_INSTALL_DIR})
install(DIRECTORY DESTINATION ${MTK_PLUGIN_INSTALL_DIR})
# pkg-config: the same library for builds without CMake (the prefix is the install's).
file(RELATIVE_PATH MTK_PC_TO_PREFIX "/prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/prefix")
string(REGEX REPLACE "/$" "" MTK_PC_TO_PREFIX "${MTK_PC_TO_PREFIX}")
configure_file(cmake/mtk.pc.in "${CMAKE_BINARY_DIR}/mtk.pc" @ONLY)
install(FILES "${CMAKE_BINARY_DIR}/mtk.pc" DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# A Debian package of everything installed (cpack -G DEB in the build folder): the mtk
# command, libmtk, the SDK's headers and CMake/pkg-config files, the Python module. Library
# dependencies are read off the binaries by dpkg-shlibdeps; the Python module adds its own.
set(CPACK_PACKAGE_NAME mtk)
set(CPACK_PACKAGE_VENDOR "mtk")
set(CPACK_PACKAGE_CONTACT "mtk developers <mtk@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "motion toolkit: read, convert, clean and generate motion capture")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# Eigen's headers: the SDK's headers include them.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libeigen3-dev")
if(TARGET mtk_python)
  # The module is built for one Python version (its file name says which).
  string(REPLACE "." ";" python_version "${MTK_PYTHON_VERSION}")
  list(GET python_version 1 python_minor)
  math(EXPR python_next "${python_minor} + 1")
  string(APPEND CPACK_DEBIAN_PACKAGE_DEPENDS ", python3 (>= ${MTK_PYTHON_VERSION}), python3 (<< 3.${python_next}), python3-numpy")
endif()
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "python3-tqdm, python3-dask, python3-distributed")
include(CPack)

if(MTK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MTK_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
