# The npz exporter (NumPy archives), written with the mtk_npy library (formats/npy).
find_package(ZLIB REQUIRED)
mtk_add_plugin(npz SOURCES npz_exporter.cpp LIBRARIES mtk::npy ZLIB::ZLIB)
