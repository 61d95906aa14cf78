# The npz exporter (NumPy archives), and the .npy/.npz writer it shares with the VRNN's
# feature export, which links this plugin for it.
find_package(ZLIB REQUIRED)
mtk_add_plugin(npz SOURCES npz_exporter.cpp npy.cpp LIBRARIES ZLIB::ZLIB)
target_include_directories(mtk_plugin_npz PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
