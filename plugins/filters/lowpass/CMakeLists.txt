mtk_add_plugin(lowpass SOURCES lowpass.cpp)
