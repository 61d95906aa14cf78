# Binary FBX 7.4 export, written here (the node-record layout is documented by the open
# readers and writers: Blender's io_scene_fbx, Assimp's FBX parser).
mtk_add_plugin(fbx SOURCES fbx_plugin.cpp fbx_binary.cpp fbx_writer.cpp LIBRARIES mtk::render mtk::ops)
