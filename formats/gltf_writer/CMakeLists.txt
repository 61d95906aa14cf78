# mtk_gltf_writer: the glTF 2.0 writer, a library and not a plugin. The gltf exporter
# wraps it for files; the html exporter (mtk view) embeds the glb it makes in the page.
# Two plugins share it through this library, never through each other.
find_package(TinyGLTF REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
add_library(mtk_gltf_writer STATIC gltf_writer.cpp)
add_library(mtk::gltf_writer ALIAS mtk_gltf_writer)
target_include_directories(mtk_gltf_writer PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(mtk_gltf_writer PUBLIC mtk::core PRIVATE TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json mtk::render mtk::ops)
