mtk_add_plugin(mirror SOURCES mirror.cpp)
