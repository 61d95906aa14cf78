# mtk_npy: NumPy .npy headers and .npz archives, a library and not a plugin: the npz
# exporter writes its arrays with it, and `mtk features` (the VRNN plugin) its .npy files.
find_package(ZLIB REQUIRED)
add_library(mtk_npy STATIC npy.cpp)
add_library(mtk::npy ALIAS mtk_npy)
target_include_directories(mtk_npy PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(mtk_npy PUBLIC mtk::core PRIVATE ZLIB::ZLIB)
