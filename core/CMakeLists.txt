# mtk_core: the skeleton/motion model, FK, errors, I/O and the plugin registry.
# Depends on Eigen only and knows no file format.
add_library(mtk_core SHARED
  src/error.cpp
  src/math.cpp
  src/skeleton.cpp
  src/motion.cpp
  src/clip.cpp
  src/fk.cpp
  src/options.cpp
  src/io.cpp
  src/registry.cpp
  src/input.cpp
  src/threads.cpp
  src/units.cpp
  src/clip_ops.cpp
  src/signal.cpp
  src/nesting.cpp
  src/suggest.cpp
)
add_library(mtk::core ALIAS mtk_core)
target_include_directories(mtk_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mtk_core PUBLIC Eigen3::Eigen PRIVATE ${CMAKE_DL_LIBS})
target_compile_features(mtk_core PUBLIC cxx_std_20)
# One Eigen memory layout for mtk and every plugin, whatever CPU flags each is built with:
# fixed-size types (Vec3, Quat) 16-byte aligned, heap arrays 64-byte aligned. The first
# keeps the structs plugins share with core identical; the second makes vectorized sums
# independent of where a buffer happens to land, so training is bit-reproducible.
target_compile_definitions(mtk_core PUBLIC EIGEN_MAX_ALIGN_BYTES=64 EIGEN_MAX_STATIC_ALIGN_BYTES=16)
set_target_properties(mtk_core PROPERTIES OUTPUT_NAME mtk_core EXPORT_NAME core VERSION ${PROJECT_VERSION} SOVERSION 0)
install(TARGETS mtk_core EXPORT mtkTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
# The public surface: the model, FK, the registry, the plugin interfaces and options.
# detail/ holds helpers the built-in parsers share (text scanning, chunking, threads,
# nesting limits, suggestions); they are no part of the SDK and are not installed.
install(DIRECTORY include/mtk DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} PATTERN detail EXCLUDE)
