mtk_add_plugin(root SOURCES root.cpp)
