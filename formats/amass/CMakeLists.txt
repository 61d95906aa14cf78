# The AMASS exporter: a clip on the SMPL rig as SMPL-family parameters (.npz), with the
# shared SMPL joint table and frame conversions (mtk::ops) and the .npz writer (mtk_npy).
mtk_add_plugin(amass SOURCES amass_exporter.cpp LIBRARIES mtk::ops mtk::npy)
