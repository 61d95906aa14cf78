# C3D in (C3D.org's format for optical motion capture): read here, from the layout in C3D.org's
# user guide; no Debian package reads C3D.
# A documented marker set becomes a skeleton through mtk::ops (joint centres, then the
# positions solve).
mtk_add_plugin(c3d SOURCES c3d_plugin.cpp c3d_file.cpp LIBRARIES mtk::ops)
