find_package(GTest REQUIRED)
find_package(assimp REQUIRED)
include(GoogleTest)

# Where the tests find data: the samples in the repo, and the shared corpus when present.
set(MTK_SHARED_DATA "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "real mocap corpus used by the corpus tests (skipped if absent)")

add_library(mtk_test_support STATIC support/test_support.cpp support/assimp_check.cpp)
target_include_directories(mtk_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(mtk_test_support PUBLIC mtk::core mtk::builtins GTest::gtest PRIVATE assimp::assimp)
target_compile_definitions(mtk_test_support PUBLIC
  MTK_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  MTK_SHARED_DATA="${MTK_SHARED_DATA}"
  MTK_BINARY="$<TARGET_FILE:mtk>"
  MTK_TEST_PLUGIN_DIR="${CMAKE_CURRENT_BINARY_DIR}/plugins")

function(mtk_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBRARIES;PROPERTIES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE mtk_test_support GTest::gtest_main ${ARG_LIBRARIES})
  add_dependencies(${name} mtk)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 ${ARG_PROPERTIES})
endfunction()

mtk_add_test(core_tests SOURCES
  core/math_test.cpp core/skeleton_fk_test.cpp core/clip_test.cpp core/options_test.cpp
  core/io_test.cpp core/text_scanner_test.cpp core/registry_test.cpp core/limits_test.cpp core/fixed_number_test.cpp)
mtk_add_test(bvh_tests SOURCES formats/bvh_test.cpp)
mtk_add_test(asf_amc_tests SOURCES formats/asf_amc_test.cpp)
mtk_add_test(csv_tests SOURCES formats/csv_test.cpp)
mtk_add_test(names_tests SOURCES formats/names_test.cpp)
find_package(ZLIB REQUIRED)
mtk_add_test(npz_tests SOURCES formats/npz_test.cpp LIBRARIES ZLIB::ZLIB)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
mtk_add_test(image_tests SOURCES formats/image_test.cpp LIBRARIES PkgConfig::CAIRO)
mtk_add_test(cli_tests SOURCES cli/cli_test.cpp)
find_package(nlohmann_json 3 REQUIRED)
mtk_add_test(gltf_tests SOURCES formats/gltf_test.cpp LIBRARIES nlohmann_json::nlohmann_json assimp::assimp)
mtk_add_test(fbx_tests SOURCES formats/fbx_test.cpp LIBRARIES nlohmann_json::nlohmann_json assimp::assimp)
mtk_add_test(c3d_tests SOURCES formats/c3d_test.cpp)
find_package(OpenEXR 3 REQUIRED)
mtk_add_test(exr_tests SOURCES formats/exr_test.cpp LIBRARIES OpenEXR::OpenEXR)
mtk_add_test(assimp_tests SOURCES formats/assimp_test.cpp LIBRARIES assimp::assimp)
mtk_add_test(filter_tests SOURCES filters/filters_test.cpp LIBRARIES mtk::ops)
find_package(nlohmann_json 3 REQUIRED)
# Tests that run `cmake --install` of this build tree take turns: concurrent installs race on
# its install_manifest.txt (under ctest -j2 one failed in 0.05 s now and then).
mtk_add_test(sdk_tests SOURCES sdk/sdk_test.cpp LIBRARIES nlohmann_json::nlohmann_json PROPERTIES RESOURCE_LOCK build_tree_install)
# Programs linking libmtk are built with this build's compiler and sanitizer flags (an
# instrumented libmtk needs the sanitizer runtime in the program).
set(example_flags "")
if(MTK_SANITIZE OR MTK_BUILD_FUZZERS)
  set(example_flags "-fsanitize=address,undefined")
endif()
target_compile_definitions(sdk_tests PRIVATE MTK_CMAKE="${CMAKE_COMMAND}" MTK_BUILD_DIR="${CMAKE_BINARY_DIR}"
  MTK_EXAMPLE_CXX="${CMAKE_CXX_COMPILER}" MTK_EXAMPLE_CXX_FLAGS="${example_flags}")
add_dependencies(sdk_tests mtk_test_plugins)
mtk_add_test(corpus_tests SOURCES corpus/corpus_test.cpp)

mtk_add_test(vrnn_model_tests SOURCES vrnn/model_test.cpp LIBRARIES nlohmann_json::nlohmann_json)
target_include_directories(vrnn_model_tests PRIVATE ${CMAKE_SOURCE_DIR}/plugins/vrnn)
target_link_libraries(vrnn_model_tests PRIVATE mtk_vrnn_flags)
mtk_add_test(vrnn_plugin_tests SOURCES vrnn/plugin_test.cpp LIBRARIES mtk_plugin_vrnn mtk_vrnn_flags)
target_include_directories(vrnn_plugin_tests PRIVATE ${CMAKE_SOURCE_DIR}/plugins/vrnn/src)
mtk_add_test(vrnn_motion_tests SOURCES vrnn/motion_test.cpp LIBRARIES mtk_plugin_vrnn mtk_vrnn_flags)
target_include_directories(vrnn_motion_tests PRIVATE ${CMAKE_SOURCE_DIR}/plugins/vrnn/src)

find_package(ZLIB REQUIRED)
mtk_add_test(fuzz_regression_tests SOURCES fuzz/regression_test.cpp fuzz/targets.cpp LIBRARIES mtk_plugin_vrnn mtk_vrnn_flags ZLIB::ZLIB)
target_include_directories(fuzz_regression_tests PRIVATE ${CMAKE_SOURCE_DIR}/plugins/vrnn/src ${CMAKE_SOURCE_DIR}/formats/assimp)
target_compile_definitions(fuzz_regression_tests PRIVATE MTK_FUZZ_SKELETON="${CMAKE_SOURCE_DIR}/examples/data/01.asf")
mtk_add_test(hostile_tests SOURCES cli/hostile_test.cpp LIBRARIES ZLIB::ZLIB)
add_dependencies(hostile_tests mtk_test_plugins)

add_test(NAME Package.DebianPackageDeclaresItsDependenciesAndRuns
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sdk/package_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR} "${MTK_PYTHON_EXECUTABLE}")
set_tests_properties(Package.DebianPackageDeclaresItsDependenciesAndRuns PROPERTIES RESOURCE_LOCK build_tree_install)
set_tests_properties(Package.DebianPackageDeclaresItsDependenciesAndRuns PROPERTIES TIMEOUT 600)

# No binary of the build tree loads libraries from the folder it is run in (the package
# test checks the installed trees the same way).
add_test(NAME Runpath.BuildTreeHasNoElementResolvedAgainstTheCurrentFolder
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sdk/runpath_check.sh ${CMAKE_BINARY_DIR}/bin ${CMAKE_LIBRARY_OUTPUT_DIRECTORY} ${CMAKE_BINARY_DIR}/python ${CMAKE_BINARY_DIR}/tests/plugins)

# The Python module's tests (pytest), against the module in build/python and the CLI.
if(TARGET mtk_python)
  add_test(NAME Python.Module COMMAND ${MTK_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(Python.Module PROPERTIES TIMEOUT 900 ENVIRONMENT
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;MTK_BINARY=$<TARGET_FILE:mtk>;MTK_SOURCE_DIR=${CMAKE_SOURCE_DIR};MTK_SHARED_DATA=${MTK_SHARED_DATA};MTK_TEST_PLUGIN_DIR=${CMAKE_CURRENT_BINARY_DIR}/plugins")
  add_dependencies(mtk_python mtk_test_plugins)
endif()

add_subdirectory(plugins)
add_dependencies(core_tests mtk_test_plugins)
add_dependencies(cli_tests mtk_test_plugins)

# Every public header compiles on its own (no hidden include-order dependencies): one unit
# per header under ROOT matching GLOB, each including it twice (the include guard works).
function(mtk_add_header_checks target)
  cmake_parse_arguments(ARG "" "ROOT;GLOB" "LIBRARIES" ${ARGN})
  file(GLOB_RECURSE headers RELATIVE "${ARG_ROOT}" "${ARG_ROOT}/${ARG_GLOB}")
  set(units "")
  foreach(header IN LISTS headers)
    string(MAKE_C_IDENTIFIER "${header}" id)
    set(unit "${CMAKE_CURRENT_BINARY_DIR}/include_checks/${target}_${id}.cpp")
    file(CONFIGURE OUTPUT "${unit}" CONTENT "#include <${header}>\n#include <${header}>  // include guard works\n")
    list(APPEND units "${unit}")
  endforeach()
  add_library(${target} OBJECT ${units})
  target_include_directories(${target} PRIVATE "${ARG_ROOT}")
  target_link_libraries(${target} PRIVATE ${ARG_LIBRARIES})
endfunction()
mtk_add_header_checks(mtk_header_checks ROOT "${CMAKE_SOURCE_DIR}/core/include" GLOB "mtk/*.hpp" LIBRARIES mtk::core)
# The VRNN's header-only model too, compiled as the plugin compiles it.
find_package(OpenMP REQUIRED)
mtk_add_header_checks(mtk_vrnn_header_checks ROOT "${CMAKE_SOURCE_DIR}/plugins/vrnn" GLOB "model/*.hpp"
  LIBRARIES mtk::core mtk_vrnn_flags OpenMP::OpenMP_CXX)
# The libraries plugins share: the operations, and rendering (cairo_stream needs Cairo).
mtk_add_header_checks(mtk_ops_header_checks ROOT "${CMAKE_SOURCE_DIR}/ops/include" GLOB "mtk/*.hpp" LIBRARIES mtk::ops)
mtk_add_header_checks(mtk_render_header_checks ROOT "${CMAKE_SOURCE_DIR}/render/include" GLOB "mtk/*.hpp"
  LIBRARIES mtk::render PkgConfig::CAIRO)
add_test(NAME public_headers_compile_alone
  COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target mtk_header_checks mtk_vrnn_header_checks mtk_ops_header_checks mtk_render_header_checks)

# mtk view in headless chromium (skipped with a message when chromium is missing).
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
mtk_add_test(view_tests SOURCES cli/view_test.cpp LIBRARIES PkgConfig::CAIRO PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)
target_compile_definitions(view_tests PRIVATE MTK_TEST_OUTPUT="${CMAKE_BINARY_DIR}/test-output")
