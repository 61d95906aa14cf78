# Pictures of motion: PNG, SVG and PDF contact sheets (Cairo) and animated GIF previews (giflib).
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
find_package(GIF REQUIRED)
mtk_add_plugin(image SOURCES sheet.cpp gif_writer.cpp image_plugin.cpp LIBRARIES PkgConfig::CAIRO GIF::GIF mtk::render)
