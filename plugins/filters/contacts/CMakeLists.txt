mtk_add_plugin(contacts SOURCES contacts.cpp LIBRARIES mtk::ops)
