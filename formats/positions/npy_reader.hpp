#pragma once
// NumPy .npy arrays of floats, as np.save writes them (format versions 1-3, little-endian
// float32 or float64, C order). Pickled objects are refused: a file never runs code here.

#include <mtk/io.hpp>

#include <cstddef>
#include <string>
#include <vector>

namespace mtk::positions {

struct NpyArray {
  std::vector<std::size_t> shape;
  std::vector<double> values;  // C order
};

// Throws Error(bad_input) naming the file for anything else, with what it found.
NpyArray read_npy(const InputSource& source, double budget_bytes);

}  // namespace mtk::positions
