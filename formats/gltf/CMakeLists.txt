# glTF 2.0 export (.gltf with embedded or separate buffers, .glb), written through tinygltf.
mtk_add_plugin(gltf SOURCES gltf_plugin.cpp LIBRARIES mtk::gltf_writer mtk::ops)
