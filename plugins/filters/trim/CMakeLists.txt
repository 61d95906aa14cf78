mtk_add_plugin(trim SOURCES trim.cpp)
