mtk_add_plugin(resample SOURCES resample.cpp)
