#include "c3d_file.hpp"

#include <mtk/error.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

namespace mtk::c3d {

namespace {

constexpr std::size_t block_bytes = 512;
constexpr unsigned char key_byte = 0x50;  // the second byte of the header and the parameter section

std::string trimmed(std::string_view text) {
  std::size_t end = text.size();
  while (end > 0 && (text[end - 1] == ' ' || text[end - 1] == '\0')) --end;
  std::size_t begin = 0;
  while (begin < end && text[begin] == ' ') ++begin;
  return std::string(text.substr(begin, end - begin));
}

std::string upper(std::string text) {
  for (char& c : text)
    if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
  return text;
}

}  // namespace

const char* to_string(NumberFormat format) {
  switch (format) {
    case NumberFormat::intel:
      return "Intel";
    case NumberFormat::dec:
      return "DEC";
    case NumberFormat::mips:
      return "SGI/MIPS";
  }
  return "?";
}

bool looks_like_c3d(std::string_view head) {
  if (head.size() < 4 || static_cast<unsigned char>(head[1]) != key_byte || static_cast<unsigned char>(head[0]) < 2) return false;
  const std::size_t parameters = (static_cast<unsigned char>(head[0]) - 1) * block_bytes;
  if (head.size() < parameters + 4) return true;  // the header alone says so
  const auto processor = static_cast<unsigned char>(head[parameters + 3]);
  return processor >= 84 && processor <= 86;
}

void File::fail(std::size_t at, const std::string& message) const {
  throw Error(ErrorCode::bad_input, "at byte " + std::to_string(at) + ": " + message, SourceLocation{name_, 0, 0});
}

float File::read_float(std::size_t at) const {
  if (at + 4 > bytes_.size()) fail(at, "the file ends inside a number");
  unsigned char b[4];
  std::memcpy(b, bytes_.data() + at, 4);
  std::uint32_t bits = 0;
  switch (format_) {
    case NumberFormat::intel:
      bits = b[0] | (b[1] << 8) | (b[2] << 16) | (std::uint32_t{b[3]} << 24);
      break;
    case NumberFormat::mips:
      bits = b[3] | (b[2] << 8) | (b[1] << 16) | (std::uint32_t{b[0]} << 24);
      break;
    case NumberFormat::dec: {
      // VAX F_floating: 16-bit words in the other order, an exponent biased by 128 on a
      // 0.1f mantissa, so the IEEE float of the same bits is four times the value. An
      // exponent of zero is zero (or a reserved operand, read as zero).
      bits = b[2] | (b[3] << 8) | (b[0] << 16) | (std::uint32_t{b[1]} << 24);
      if (((bits >> 23) & 0xff) == 0) return 0.0f;
      return std::bit_cast<float>(bits) / 4.0f;
    }
  }
  return std::bit_cast<float>(bits);
}

std::int16_t File::read_int16(std::size_t at) const {
  if (at + 2 > bytes_.size()) fail(at, "the file ends inside a number");
  const auto b0 = static_cast<unsigned char>(bytes_[at]), b1 = static_cast<unsigned char>(bytes_[at + 1]);
  const std::uint16_t v =
      format_ == NumberFormat::mips ? static_cast<std::uint16_t>((b0 << 8) | b1) : static_cast<std::uint16_t>(b0 | (b1 << 8));
  return static_cast<std::int16_t>(v);
}

File::File(std::string_view bytes, std::string name) : bytes_(bytes), name_(std::move(name)) {
  if (bytes_.size() < block_bytes)
    fail(0, "a C3D file starts with a 512-byte header; this file has " + std::to_string(bytes_.size()) + " bytes");
  if (static_cast<unsigned char>(bytes_[1]) != key_byte)
    fail(1, "not a C3D file (its second byte is " + std::to_string(static_cast<unsigned char>(bytes_[1])) + ", C3D's is 80)");
  header_.parameter_block = static_cast<unsigned char>(bytes_[0]);
  if (header_.parameter_block < 2)
    fail(0, "the parameter section is said to start in block " + std::to_string(header_.parameter_block) + ", inside the header");
  const std::size_t parameter_start = static_cast<std::size_t>(header_.parameter_block - 1) * block_bytes;
  if (parameter_start + 4 > bytes_.size())
    fail(0, "the parameter section (block " + std::to_string(header_.parameter_block) + ") is past the end of the file");
  const auto processor = static_cast<unsigned char>(bytes_[parameter_start + 3]);
  if (processor == 84)
    format_ = NumberFormat::intel;
  else if (processor == 85)
    format_ = NumberFormat::dec;
  else if (processor == 86)
    format_ = NumberFormat::mips;
  else
    fail(parameter_start + 3, "unknown processor type " + std::to_string(processor) + " (C3D knows 84 Intel, 85 DEC, 86 SGI/MIPS)");

  // Header words are 1-based in the user guide; word w sits at byte 2 * (w - 1).
  auto word = [&](int w) { return read_int16(static_cast<std::size_t>(2 * (w - 1))); };
  auto uword = [&](int w) { return read_uint16(static_cast<std::size_t>(2 * (w - 1))); };
  header_.points = uword(2);
  header_.analog_per_frame = uword(3);
  header_.first_frame = uword(4);
  header_.last_frame = uword(5);
  header_.scale = read_float(12);
  header_.data_block = uword(9);
  header_.analog_samples_per_frame = uword(10);
  header_.frame_rate = read_float(20);
  if (word(150) == 12345) {
    const int events = std::clamp<int>(word(151), 0, 18);
    for (int e = 0; e < events; ++e) {
      const float time = read_float(static_cast<std::size_t>(2 * (153 - 1) + 4 * e));
      std::string label = trimmed(bytes_.substr(static_cast<std::size_t>(2 * (199 - 1) + 4 * e), 4));
      header_.events.emplace_back(std::move(label), time);
    }
  }
  read_parameters();
}

void File::read_parameters() {
  const std::size_t start = static_cast<std::size_t>(header_.parameter_block - 1) * block_bytes;
  std::size_t at = start + 4;
  struct GroupName {
    int id;
    std::string name;
  };
  std::vector<GroupName> group_names;
  std::vector<std::pair<int, Parameter>> pending;  // group id, parameter (groups may follow their parameters)
  auto byte = [&](std::size_t p) {
    if (p >= bytes_.size()) fail(p, "the parameter section ends inside a record");
    return static_cast<unsigned char>(bytes_[p]);
  };
  auto take = [&](std::size_t p, std::size_t n) {
    if (p > bytes_.size() || n > bytes_.size() - p) fail(p, "the parameter section ends inside a record");
    return bytes_.substr(p, n);
  };
  for (std::size_t records = 0;; ++records) {
    if (at >= bytes_.size()) fail(at, "the parameter section has no end (no record with a zero offset)");
    const auto name_length = static_cast<signed char>(byte(at));
    if (name_length == 0) break;  // some writers end the list with an empty name
    const auto id = static_cast<signed char>(byte(at + 1));
    const std::size_t record = at;
    const std::size_t n = static_cast<std::size_t>(std::abs(name_length));
    std::string name = upper(trimmed(take(at + 2, n)));
    const std::size_t offset_at = at + 2 + n;
    const auto offset = static_cast<std::uint16_t>(read_int16(offset_at));
    std::size_t p = offset_at + 2;
    if (id == 0) fail(record, "parameter record '" + name + "' belongs to group 0, which no group can have");
    if (id < 0) {
      const std::size_t d = byte(p);
      std::string description = trimmed(take(p + 1, d));
      group_names.push_back({-id, name});
      groups_.emplace_back(name, std::move(description));
    } else {
      Parameter parameter;
      parameter.name = name;
      parameter.offset = record;
      parameter.type = static_cast<signed char>(byte(p));
      if (parameter.type != -1 && parameter.type != 1 && parameter.type != 2 && parameter.type != 4)
        fail(p, "parameter '" + name + "' has type " + std::to_string(parameter.type) + " (C3D's are -1 text, 1 byte, 2 integer, 4 float)");
      const std::size_t dimensions = byte(p + 1);
      if (dimensions > 7) fail(p + 1, "parameter '" + name + "' has " + std::to_string(dimensions) + " dimensions (C3D allows 7)");
      std::size_t count = 1;
      for (std::size_t d = 0; d < dimensions; ++d) {
        parameter.dimensions.push_back(byte(p + 2 + d));
        count *= static_cast<std::size_t>(parameter.dimensions.back());
      }
      p += 2 + dimensions;
      // Seven dimensions of at most 255 are under 2^56 elements: no overflow before this check.
      const std::size_t size = count * static_cast<std::size_t>(std::abs(parameter.type));
      parameter.data = take(p, size);
      p += size;
      const std::size_t d = byte(p);
      parameter.description = trimmed(take(p + 1, d));
      pending.emplace_back(id, std::move(parameter));
    }
    if (offset == 0) break;
    at = offset_at + offset;
    if (records > 1000000) fail(record, "the parameter section holds more than a million records");
  }
  for (auto& [group_id, parameter] : pending) {
    const int id = group_id;  // a structured binding cannot be captured by clang 14
    const auto group = std::find_if(group_names.begin(), group_names.end(), [&](const GroupName& g) { return g.id == id; });
    // A parameter of a group never declared keeps a number for a name, as other readers do.
    parameter.group = group == group_names.end() ? "GROUP" + std::to_string(id) : group->name;
    parameters_.push_back(std::move(parameter));
  }
}

const Parameter* File::find(std::string_view group, std::string_view name) const {
  for (const Parameter& p : parameters_)
    if (p.group == group && p.name == name) return &p;
  return nullptr;
}

std::optional<std::vector<double>> File::numbers(std::string_view group, std::string_view name, bool unsigned_integers) const {
  const Parameter* p = find(group, name);
  if (!p || p->type == -1) return std::nullopt;
  std::vector<double> out;
  const std::size_t begin = static_cast<std::size_t>(p->data.data() - bytes_.data());
  const std::size_t width = static_cast<std::size_t>(p->type);
  for (std::size_t at = 0; at + width <= p->data.size(); at += width) {
    if (p->type == 1)
      out.push_back(static_cast<unsigned char>(p->data[at]));
    else if (p->type == 2)
      out.push_back(unsigned_integers ? read_uint16(begin + at) : read_int16(begin + at));
    else
      out.push_back(read_float(begin + at));
  }
  return out;
}

std::optional<double> File::number(std::string_view group, std::string_view name, bool unsigned_integers) const {
  auto values = numbers(group, name, unsigned_integers);
  if (!values || values->empty()) return std::nullopt;
  return values->front();
}

std::optional<std::vector<std::string>> File::texts(std::string_view group, std::string_view name) const {
  const Parameter* p = find(group, name);
  if (!p || p->type != -1) return std::nullopt;
  std::vector<std::string> out;
  if (p->dimensions.empty()) {
    out.push_back(trimmed(p->data));
    return out;
  }
  const auto width = static_cast<std::size_t>(p->dimensions.front());
  if (width == 0) return out;
  for (std::size_t at = 0; at + width <= p->data.size(); at += width) out.push_back(trimmed(p->data.substr(at, width)));
  return out;
}

std::optional<std::string> File::text(std::string_view group, std::string_view name) const {
  auto values = texts(group, name);
  if (!values || values->empty()) return std::nullopt;
  return values->front();
}

std::vector<std::string> File::split_texts(std::string_view group, std::string_view name) const {
  std::vector<std::string> out = texts(group, name).value_or(std::vector<std::string>{});
  for (int part = 2;; ++part) {
    auto more = texts(group, std::string(name) + std::to_string(part));
    if (!more) break;
    out.insert(out.end(), more->begin(), more->end());
  }
  return out;
}

}  // namespace mtk::c3d
