# The HumanML3D feature exporter (.npy of 263 numbers per frame), the representation
# computed by the shared operation (mtk/ops/humanml3d.hpp) and written with mtk_npy.
mtk_add_plugin(humanml3d SOURCES humanml3d_exporter.cpp LIBRARIES mtk::ops mtk::npy)
