# Joint positions (.npy: frames x joints x 3) in named layouts, solved onto a skeleton by
# the shared operation (mtk/ops/positions_solve.hpp).
mtk_add_plugin(positions SOURCES positions_plugin.cpp npy_reader.cpp LIBRARIES mtk::ops)
