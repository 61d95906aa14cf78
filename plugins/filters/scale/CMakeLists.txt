mtk_add_plugin(scale SOURCES scale.cpp)
