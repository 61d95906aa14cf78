# The VRNN synthesizer. The model (model/) is header-only and templated on the scalar;
# src/ holds data, training, generation, evaluation and the plugin.
find_package(OpenMP REQUIRED)
find_package(ZLIB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)

option(MTK_VRNN_NATIVE "Compile the VRNN for this machine's CPU (-march=native): AVX2/FMA make training ~2x faster" ON)

# The bundled models are compiled in, so `mtk synth vrnn` works with no files around:
# models/cmu.vrnn (the default) and models/paper.vrnn (the paper's sizes and features).
set(bundled_cpp "${CMAKE_CURRENT_BINARY_DIR}/bundled_model.cpp")
set(body "")
foreach(name cmu paper steer action)
  set(file "${CMAKE_CURRENT_SOURCE_DIR}/models/${name}.vrnn")
  if(EXISTS "${file}")
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${file}")
    file(READ "${file}" hex HEX)
    string(LENGTH "${hex}" hex_length)
    math(EXPR byte_count "${hex_length} / 2")
    string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," bytes "${hex}")
    string(REGEX REPLACE "(0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,)" "\\1\n" bytes "${bytes}")
    string(APPEND body "  if (name == \"${name}\") {\n    static const unsigned char bytes[${byte_count}] = {\n${bytes}};\n    return decode_model(std::string_view(reinterpret_cast<const char*>(bytes), sizeof bytes), \"the bundled model ${name} (plugins/vrnn/models/${name}.vrnn)\");\n  }\n")
  endif()
endforeach()
file(CONFIGURE OUTPUT "${bundled_cpp}" CONTENT "// Generated from plugins/vrnn/models/*.vrnn by plugins/vrnn/CMakeLists.txt.
#include \"model_file.hpp\"
namespace mtk::vrnn {
Model bundled_model(const std::string& name) {
@body@  throw Error(ErrorCode::usage, \"this build has no bundled VRNN model '\" + name + \"' (plugins/vrnn/models/\" + name + \".vrnn was missing at build time): pass --model FILE\");
}
}  // namespace mtk::vrnn
" @ONLY)

mtk_add_plugin(vrnn SOURCES
  src/rig.cpp
  src/features.cpp
  src/rotations.cpp
  src/controls.cpp
  src/actions.cpp
  src/dataset.cpp
  src/model_file.cpp
  src/training.cpp
  src/generate.cpp
  src/steer.cpp
  src/evaluation.cpp
  src/steer_eval.cpp
  src/plot.cpp
  src/settings.cpp
  src/synthesis.cpp
  src/tasks.cpp
  src/vrnn_plugin.cpp
  "${bundled_cpp}"
  LIBRARIES OpenMP::OpenMP_CXX ZLIB::ZLIB PkgConfig::CAIRO mtk::npy
)
# Its rig and the retarget, resample, unit and axis steps come from the shared motion operations.
target_link_libraries(mtk_plugin_vrnn PUBLIC nlohmann_json::nlohmann_json mtk::ops mtk::render)
target_include_directories(mtk_plugin_vrnn PRIVATE src PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
# How the VRNN code is compiled, shared with its tests (template code instantiated in both
# must be compiled alike).
add_library(mtk_vrnn_flags INTERFACE)
# Eigen's own OpenMP would nest inside ours: with one thread asked it made training 7x slower.
target_compile_definitions(mtk_vrnn_flags INTERFACE EIGEN_DONT_PARALLELIZE)
if(MTK_VRNN_NATIVE)
  target_compile_options(mtk_vrnn_flags INTERFACE -march=native)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # GCC 12 warns falsely inside Eigen's AVX-512 kernels.
    target_compile_options(mtk_vrnn_flags INTERFACE -Wno-maybe-uninitialized -Wno-uninitialized)
  endif()
  # mtk_core fixes Eigen's alignment for everyone (see core/CMakeLists.txt), so AVX here
  # does not change the layout of the Vec3 and Quat storage shared with core.
endif()
target_link_libraries(mtk_plugin_vrnn PRIVATE mtk_vrnn_flags)
