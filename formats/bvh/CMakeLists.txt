mtk_add_plugin(bvh SOURCES bvh_plugin.cpp bvh_reader.cpp bvh_writer.cpp)
