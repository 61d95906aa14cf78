# mtk_npy: NumPy .npy arrays and .npz archives, written and read; a library and not a
# plugin: the npz exporter and `mtk features` (the VRNN plugin) write with it, the
# positions importer reads with it.
find_package(ZLIB REQUIRED)
add_library(mtk_npy STATIC npy.cpp npy_reader.cpp pickle_reader.cpp)
add_library(mtk::npy ALIAS mtk_npy)
target_include_directories(mtk_npy PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(mtk_npy PUBLIC mtk::core PRIVATE ZLIB::ZLIB)
