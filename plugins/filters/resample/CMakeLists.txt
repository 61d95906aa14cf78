mtk_add_plugin(resample SOURCES resample.cpp LIBRARIES mtk::ops)
