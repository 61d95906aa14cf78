# Joint positions (.npy, .npz) in named layouts, solved onto a skeleton by the shared
# operation (mtk/ops/positions_solve.hpp); arrays read with the mtk_npy library.
mtk_add_plugin(positions SOURCES positions_plugin.cpp layouts.cpp amass.cpp csv_positions.cpp LIBRARIES mtk::ops mtk::npy)
