# glTF 2.0 export (.gltf with embedded or separate buffers, .glb), written through tinygltf.
find_package(TinyGLTF REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
mtk_add_plugin(gltf SOURCES gltf_plugin.cpp gltf_writer.cpp
  LIBRARIES TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json mtk::motion_ops)
