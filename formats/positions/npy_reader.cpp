#include "npy_reader.hpp"

#include <mtk/error.hpp>

#include <charconv>
#include <cstdint>
#include <cstring>
#include <limits>

namespace mtk::positions {

namespace {

// The value of `key` in the header's Python dict literal ("'descr': '<f8', ..."), as text.
std::string dict_value(const std::string& header, const std::string& key) {
  const std::size_t at = header.find("'" + key + "'");
  if (at == std::string::npos) return {};
  std::size_t i = header.find(':', at);
  if (i == std::string::npos) return {};
  ++i;
  while (i < header.size() && header[i] == ' ') ++i;
  if (i >= header.size()) return {};
  if (header[i] == '(') {
    const std::size_t end = header.find(')', i);
    return end == std::string::npos ? std::string() : header.substr(i, end - i + 1);
  }
  if (header[i] == '\'') {
    const std::size_t end = header.find('\'', i + 1);
    return end == std::string::npos ? std::string() : header.substr(i + 1, end - i - 1);
  }
  std::size_t end = i;
  while (end < header.size() && header[end] != ',' && header[end] != '}') ++end;
  return header.substr(i, end - i);
}

}  // namespace

NpyArray read_npy(const InputSource& source, double budget_bytes) {
  auto fail = [&](const std::string& why) { return Error(ErrorCode::bad_input, why, SourceLocation{source.name(), 0, 0}); };
  const std::string_view bytes = source.bytes();
  if (bytes.size() < 10 || bytes.substr(0, 6) != std::string_view("\x93NUMPY", 6))
    throw fail("not a NumPy .npy file (no \\x93NUMPY magic)");
  const auto major = static_cast<unsigned char>(bytes[6]);
  std::size_t header_length = 0, offset = 0;
  if (major == 1) {
    header_length = static_cast<unsigned char>(bytes[8]) | (static_cast<std::size_t>(static_cast<unsigned char>(bytes[9])) << 8);
    offset = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) throw fail("the .npy header is cut short");
    for (int k = 0; k < 4; ++k) header_length |= static_cast<std::size_t>(static_cast<unsigned char>(bytes[8 + k])) << (8 * k);
    offset = 12;
  } else {
    throw fail(".npy format version " + std::to_string(major) + " (this reads 1 to 3)");
  }
  if (header_length > 1 << 16 || offset + header_length > bytes.size()) throw fail("the .npy header is cut short or implausibly long");
  const std::string header(bytes.substr(offset, header_length));
  const std::string descr = dict_value(header, "descr"), order = dict_value(header, "fortran_order"),
                    shape_text = dict_value(header, "shape");
  if (descr.find('O') != std::string::npos)
    throw fail("the .npy holds Python objects (pickled): mtk never unpickles a file; save the array itself (np.save(path, array))");
  std::size_t item = 0;
  if (descr == "<f8" || descr == "=f8")
    item = 8;
  else if (descr == "<f4" || descr == "=f4")
    item = 4;
  else
    throw fail("the .npy holds '" + descr + "' values; positions are read as little-endian float32 or float64 (<f4, <f8)");
  if (order != "False") throw fail("the .npy is in Fortran order; save it in C order (np.ascontiguousarray)");
  if (shape_text.size() < 2 || shape_text.front() != '(') throw fail("the .npy header has no shape");
  NpyArray array;
  std::size_t count = 1;
  const char* p = shape_text.data() + 1;
  const char* end = shape_text.data() + shape_text.size() - 1;
  while (p < end) {
    while (p < end && (*p == ' ' || *p == ',')) ++p;
    if (p >= end) break;
    std::size_t n = 0;
    const auto [next, ec] = std::from_chars(p, end, n);
    if (ec != std::errc()) throw fail("the .npy shape " + shape_text + " is not a list of whole numbers");
    p = next;
    if (n != 0 && count > std::numeric_limits<std::size_t>::max() / n) throw fail("the .npy shape " + shape_text + " is too large");
    count *= n;
    array.shape.push_back(n);
  }
  const std::size_t data = offset + header_length;
  if (count > (bytes.size() - data) / item || bytes.size() - data != count * item)
    throw fail("the .npy shape " + shape_text + " needs " + std::to_string(count * item) + " bytes of data, the file holds " +
               std::to_string(bytes.size() - data));
  if (static_cast<double>(count) * sizeof(double) > budget_bytes)
    throw fail("the array needs " + std::to_string(count * sizeof(double) / 1000000) +
               " MB, over the memory budget; raise it with --opt max_memory=MB");
  array.values.resize(count);
  const char* at = bytes.data() + data;
  for (std::size_t i = 0; i < count; ++i) {
    if (item == 8) {
      std::memcpy(&array.values[i], at + 8 * i, 8);
    } else {
      float v;
      std::memcpy(&v, at + 4 * i, 4);
      array.values[i] = v;
    }
  }
  return array;
}

}  // namespace mtk::positions
