# mtk_render (mtk::render): what the exporters that draw or dress a skeleton share: the
# box-per-bone body mesh (glTF, FBX) and Cairo output to a stream (pictures, the VRNN's
# training plots; header-only, its users link Cairo).
add_library(mtk_render STATIC src/body_mesh.cpp)
add_library(mtk::render ALIAS mtk_render)
target_include_directories(mtk_render PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(mtk_render PUBLIC mtk::core)
