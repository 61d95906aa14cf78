#pragma once
// What the .npy and the pickle readers share, inside the mtk_npy library.

#include <mtk/npy.hpp>

#include <cstdint>

namespace mtk::npy::detail {

// An unsigned little-endian integer of `bytes` (0 to 8) bytes.
std::uint64_t little(const char* p, int bytes);
// A two's-complement little-endian integer of `bytes` (0 to 8) bytes.
std::int64_t little_signed(const char* p, int bytes);

struct Header {
  std::string descr;
  bool fortran_order = false;
  std::vector<std::size_t> shape;
  std::size_t data = 0;  // where the values begin
};
// Throws Error(bad_input) naming `source`.
Header parse_header(std::string_view bytes, const std::string& source);

// An array of `descr` values (NumPy's type string) of `shape`, from exactly its bytes.
Array decode(const std::string& descr, const std::vector<std::size_t>& shape, std::string_view data, const std::string& source,
             double budget_bytes);

}  // namespace mtk::npy::detail
