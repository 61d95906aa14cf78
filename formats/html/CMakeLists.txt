# The "html" exporter behind `mtk view`: one self-contained page that plays clips in 3D.
# Its script is viewer/viewer.js with three.js, bundled by esbuild from viewer/node_modules
# (`npm ci`, pinned by viewer/package-lock.json; scripts/install-deps.sh runs it). The
# clips go in as glb from the glTF exporter, which this plugin links.
find_program(MTK_NODE node)
set(viewer ${CMAKE_CURRENT_SOURCE_DIR}/viewer)
if(NOT MTK_NODE OR NOT EXISTS ${viewer}/node_modules/three/package.json OR NOT EXISTS ${viewer}/node_modules/esbuild/package.json)
  message(WARNING "mtk view and the html exporter are not built: they need Node.js and "
                  "`npm ci --prefix formats/html/viewer` (scripts/install-deps.sh runs it)")
  return()
endif()
set(bundle ${CMAKE_CURRENT_BINARY_DIR}/viewer.bundle.js)
add_custom_command(OUTPUT ${bundle}
  COMMAND ${MTK_NODE} ${viewer}/bundle.mjs ${viewer}/viewer.js ${bundle}
  DEPENDS ${viewer}/viewer.js ${viewer}/bundle.mjs ${viewer}/package-lock.json
  COMMENT "Bundling the viewer's script (viewer.js and three.js)")
set(page_source ${CMAKE_CURRENT_BINARY_DIR}/viewer_page.cpp)
add_custom_command(OUTPUT ${page_source}
  COMMAND ${CMAKE_COMMAND} -DBUNDLE=${bundle} -DPAGE=${viewer}/page.html -DOUT=${page_source} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_page.cmake
  DEPENDS ${bundle} ${viewer}/page.html ${CMAKE_CURRENT_SOURCE_DIR}/embed_page.cmake
  COMMENT "Embedding the viewer page")
find_package(ZLIB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
mtk_add_plugin(html SOURCES html_plugin.cpp ${page_source}
  LIBRARIES mtk::gltf_writer ZLIB::ZLIB nlohmann_json::nlohmann_json)
target_include_directories(mtk_plugin_html PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
