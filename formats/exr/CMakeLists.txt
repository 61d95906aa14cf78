# EXR animation textures (OpenEXR): width = joints, height = frames, world positions in
# layer P and local rotations in layer Q, the skeleton in header attributes.
find_package(OpenEXR 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)  # ZIP chunks deflated in parallel
mtk_add_plugin(exr SOURCES exr_plugin.cpp exr_layout.cpp exr_chunks.cpp exr_writer.cpp exr_reader.cpp
  LIBRARIES OpenEXR::OpenEXR PkgConfig::LIBDEFLATE)
