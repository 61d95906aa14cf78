mtk_add_plugin(root_motion SOURCES root_motion.cpp LIBRARIES mtk::ops)
