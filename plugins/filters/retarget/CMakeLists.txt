mtk_add_plugin(retarget SOURCES retarget.cpp LIBRARIES mtk::ops)
