mtk_add_plugin(units SOURCES units.cpp)
