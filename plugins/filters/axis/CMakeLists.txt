mtk_add_plugin(axis SOURCES axis.cpp LIBRARIES mtk::ops)
