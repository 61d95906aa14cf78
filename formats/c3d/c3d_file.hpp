#pragma once
// A C3D file as C3D.org's user guide lays it out: a 512-byte header, parameter groups, then
// frames of 3D points (X, Y, Z and a residual word) and analog samples, as 16-bit integers
// or 32-bit floats in one of three number formats (Intel, DEC/VAX, SGI/MIPS). Nothing is
// copied out of the file: parameters and data are read in place from its bytes.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace mtk::c3d {

enum class NumberFormat { intel, dec, mips };
const char* to_string(NumberFormat format);

// One parameter: its type (-1 text, 1 byte, 2 16-bit integer, 4 float), dimensions and
// the bytes of its values.
struct Parameter {
  std::string group, name, description;
  int type = 0;
  std::vector<int> dimensions;
  std::string_view data;
  std::size_t offset = 0;  // of the record in the file, for messages
};

struct Header {
  int parameter_block = 0;   // 1-based 512-byte block where the parameters start
  int points = 0;            // 3D points per frame
  int analog_per_frame = 0;  // analog values per frame (channels x samples per frame)
  int first_frame = 0, last_frame = 0;
  float scale = 0;  // negative: float data
  int data_block = 0;
  int analog_samples_per_frame = 0;
  float frame_rate = 0;
  std::vector<std::pair<std::string, float>> events;  // header events: label and time
};

class File {
 public:
  // Parses the header and the parameter section of `bytes` (which must outlive the File);
  // throws Error(bad_input) naming `name` and the byte offset.
  File(std::string_view bytes, std::string name);

  NumberFormat format() const { return format_; }
  const Header& header() const { return header_; }
  const std::vector<Parameter>& parameters() const { return parameters_; }
  const std::vector<std::pair<std::string, std::string>>& groups() const { return groups_; }  // name, description

  const Parameter* find(std::string_view group, std::string_view name) const;
  // Values of a parameter as numbers (bytes, integers or floats), as texts (a text
  // parameter's columns, trailing blanks removed), or nullopt when it is absent or of
  // another kind. Integers are read signed; `unsigned_integers` reads them as C3D's
  // counts that exceed 32767 need (POINT:FRAMES, ANALOG:OFFSET with FORMAT UNSIGNED).
  std::optional<std::vector<double>> numbers(std::string_view group, std::string_view name, bool unsigned_integers = false) const;
  std::optional<std::vector<std::string>> texts(std::string_view group, std::string_view name) const;
  std::optional<double> number(std::string_view group, std::string_view name, bool unsigned_integers = false) const;
  std::optional<std::string> text(std::string_view group, std::string_view name) const;
  // POINT:LABELS then LABELS2, LABELS3... (files with more than 255 points split them).
  std::vector<std::string> split_texts(std::string_view group, std::string_view name) const;

  // Numbers of the file's format at a byte offset.
  float read_float(std::size_t at) const;
  std::int16_t read_int16(std::size_t at) const;
  std::uint16_t read_uint16(std::size_t at) const { return static_cast<std::uint16_t>(read_int16(at)); }

  std::string_view bytes() const { return bytes_; }
  const std::string& name() const { return name_; }
  [[noreturn]] void fail(std::size_t at, const std::string& message) const;

 private:
  void read_parameters();
  std::string_view bytes_;
  std::string name_;
  NumberFormat format_ = NumberFormat::intel;
  Header header_;
  std::vector<Parameter> parameters_;
  std::vector<std::pair<std::string, std::string>> groups_;
};

// True when `head` starts like a C3D file: a parameter block number and the 0x50 key.
bool looks_like_c3d(std::string_view head);

}  // namespace mtk::c3d
