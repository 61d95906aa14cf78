# mtk_core: the skeleton/motion model, FK, errors, I/O and the plugin registry.
# Depends on Eigen only and knows no file format.
add_library(mtk_core SHARED
  src/error.cpp
  src/math.cpp
  src/fixed_number.cpp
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
  src/clip_bytes.cpp
  src/isolated.cpp
  src/suggest.cpp
)
add_library(mtk::core ALIAS mtk_core)
target_include_directories(mtk_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mtk_core PUBLIC Eigen3::Eigen PRIVATE ${CMAKE_DL_LIBS})
target_compile_features(mtk_core PUBLIC cxx_std_20)
# glibc's vector math library (libmvec, glibc >= 2.35 on x86-64) for the Euler solves of
# whole curves and the sines of whole rows of channels; without it they run one by one.
include(CheckCXXSourceCompiles)
include(CMakePushCheckState)
cmake_push_check_state(RESET)
set(CMAKE_REQUIRED_LIBRARIES mvec m)
check_cxx_source_compiles([[
#include <emmintrin.h>
extern "C" __m128d _ZGVbN2vv_atan2(__m128d, __m128d);
extern "C" __m128d _ZGVbN2v_asin(__m128d);
extern "C" __m128d _ZGVbN2v_sin(__m128d);
extern "C" __m128d _ZGVbN2v_cos(__m128d);
int main() { __m128d v = _mm_set1_pd(0.5); v = _ZGVbN2vv_atan2(_ZGVbN2v_sin(v), _ZGVbN2v_asin(_ZGVbN2v_cos(v))); return _mm_cvtsd_f64(v) > 1.0; }
]] MTK_HAVE_LIBMVEC)
cmake_pop_check_state()
if(MTK_HAVE_LIBMVEC)
  target_compile_definitions(mtk_core PRIVATE MTK_HAVE_LIBMVEC=1)
  target_link_libraries(mtk_core PRIVATE mvec)
endif()
# One Eigen memory layout for mtk and every plugin, whatever CPU flags each is built with:
# fixed-size types (Vec3, Quat) 16-byte aligned, heap arrays 64-byte aligned. The first
# keeps the structs plugins share with core identical; the second makes vectorized sums
# independent of where a buffer happens to land, so training is bit-reproducible.
target_compile_definitions(mtk_core PUBLIC EIGEN_MAX_ALIGN_BYTES=64 EIGEN_MAX_STATIC_ALIGN_BYTES=16)
# No RUNPATH: it links only system libraries.
set_target_properties(mtk_core PROPERTIES OUTPUT_NAME mtk_core EXPORT_NAME core VERSION ${PROJECT_VERSION} SOVERSION 0 INSTALL_RPATH "")
install(TARGETS mtk_core EXPORT mtkTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
# The public surface: the model, FK, the registry, the plugin interfaces and options.
# detail/ holds helpers the built-in parsers share (text scanning, chunking, threads,
# nesting limits, suggestions); they are no part of the SDK and are not installed.
install(DIRECTORY include/mtk DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} PATTERN detail EXCLUDE)
