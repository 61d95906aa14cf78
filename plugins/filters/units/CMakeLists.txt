mtk_add_plugin(units SOURCES units.cpp LIBRARIES mtk::ops)
