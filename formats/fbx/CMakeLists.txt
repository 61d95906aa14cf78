# FBX in (binary 6100-7700 and ASCII) and out (binary or ASCII 7.4), both written here; the
# record layout is documented by the open readers and writers (Blender's io_scene_fbx,
# Assimp's and ufbx's parsers). Deflated arrays are inflated with libdeflate.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
mtk_add_plugin(fbx SOURCES fbx_plugin.cpp fbx_binary.cpp fbx_writer.cpp fbx_document.cpp fbx_scene.cpp fbx_curve.cpp fbx_transform.cpp
               fbx_reader.cpp LIBRARIES mtk::render mtk::ops PkgConfig::LIBDEFLATE)
