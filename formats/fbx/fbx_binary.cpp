#include "fbx_binary.hpp"

#include <mtk/error.hpp>

#include <charconv>
#include <cstring>
#include <limits>

namespace mtk::fbx {

namespace {

constexpr std::size_t null_record = 13;  // end offset, property count, property bytes, name length: all 0

}  // namespace

BinaryWriter::BinaryWriter() {
  bytes_.append("Kaydara FBX Binary  ", 20);
  bytes_.append("\0\x1a\0", 3);
  put<std::uint32_t>(version);
}

template <class T>
void BinaryWriter::put(T value) {
  // Little-endian, as every FBX file is (and as x86 and ARM store it).
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  bytes_.append(raw, sizeof(T));
}

void BinaryWriter::begin(std::string_view name) {
  if (!open_.empty()) {
    close_properties();
    open_.back().has_children = true;
  }
  if (name.size() > 255) throw Error(ErrorCode::internal, "FBX node name longer than 255 bytes");
  Open node{bytes_.size()};
  put<std::uint32_t>(0);  // end offset, patched in end()
  put<std::uint32_t>(0);  // property count
  put<std::uint32_t>(0);  // property bytes
  put<std::uint8_t>(static_cast<std::uint8_t>(name.size()));
  bytes_.append(name);
  node.properties_begin = bytes_.size();
  open_.push_back(node);
}

void BinaryWriter::scope() {
  close_properties();
  open_.back().has_children = true;
}

void BinaryWriter::close_properties() {
  Open& node = open_.back();
  if (node.properties_closed) return;
  node.properties_closed = true;
  const auto count = node.properties, length = static_cast<std::uint32_t>(bytes_.size() - node.properties_begin);
  std::memcpy(&bytes_[node.header + 4], &count, 4);
  std::memcpy(&bytes_[node.header + 8], &length, 4);
}

void BinaryWriter::end() {
  close_properties();
  const Open node = open_.back();
  open_.pop_back();
  // Children end with a null record; so does a node with neither properties nor children
  // (readers take it for an empty scope), as Blender writes them.
  if (node.has_children || node.properties == 0) bytes_.append(null_record, '\0');
  if (bytes_.size() > std::numeric_limits<std::uint32_t>::max())
    throw Error(ErrorCode::unsupported, "the FBX file would pass 4 GB, beyond what FBX 7.4's 32-bit offsets address");
  const auto end_offset = static_cast<std::uint32_t>(bytes_.size());
  std::memcpy(&bytes_[node.header], &end_offset, 4);
}

void BinaryWriter::property_header(char type) {
  if (open_.empty() || open_.back().properties_closed) throw Error(ErrorCode::internal, "FBX property outside a node's header");
  ++open_.back().properties;
  bytes_ += type;
}

void BinaryWriter::add_int16(std::int16_t v) {
  property_header('Y');
  put(v);
}
void BinaryWriter::add_bool(bool v) {
  property_header('C');
  put<std::uint8_t>(v ? 1 : 0);
}
void BinaryWriter::add_int32(std::int32_t v) {
  property_header('I');
  put(v);
}
void BinaryWriter::add_int64(std::int64_t v) {
  property_header('L');
  put(v);
}
void BinaryWriter::add_double(double v) {
  property_header('D');
  put(v);
}
void BinaryWriter::add_string(std::string_view s) {
  property_header('S');
  put(static_cast<std::uint32_t>(s.size()));
  bytes_.append(s);
}

template <class T>
void BinaryWriter::add_array_of(char type, std::span<const T> values) {
  property_header(type);
  put(static_cast<std::uint32_t>(values.size()));
  put<std::uint32_t>(0);  // encoding: stored, not deflated
  put(static_cast<std::uint32_t>(values.size_bytes()));
  bytes_.append(reinterpret_cast<const char*>(values.data()), values.size_bytes());
}
void BinaryWriter::add_array(std::span<const float> values) { add_array_of('f', values); }
void BinaryWriter::add_array(std::span<const double> values) { add_array_of('d', values); }
void BinaryWriter::add_array(std::span<const std::int32_t> values) { add_array_of('i', values); }
void BinaryWriter::add_array(std::span<const std::int64_t> values) { add_array_of('l', values); }

const std::string& BinaryWriter::finish() {
  if (!open_.empty()) throw Error(ErrorCode::internal, "FBX node left open");
  bytes_.append(null_record, '\0');
  // The footer as the FBX SDK and Blender write it: an id, padding to 16 bytes, the
  // version, 120 zero bytes and a closing magic. Readers other than the SDK ignore it.
  static const unsigned char footer_id[16] = {0xfa, 0xbc, 0xab, 0x09, 0xd0, 0xc8, 0xd4, 0x66,
                                              0xb1, 0x76, 0xfb, 0x83, 0x1c, 0xf7, 0x26, 0x7e};
  static const unsigned char footer_magic[16] = {0xf8, 0x5a, 0x8c, 0x6a, 0xde, 0xf5, 0xd9, 0x7e,
                                                 0xec, 0xe9, 0x0c, 0xe3, 0x75, 0x8f, 0x29, 0x0b};
  bytes_.append(reinterpret_cast<const char*>(footer_id), 16);
  bytes_.append(4, '\0');
  std::size_t pad = ((bytes_.size() + 15) & ~std::size_t{15}) - bytes_.size();
  bytes_.append(pad == 0 ? 16 : pad, '\0');
  put<std::uint32_t>(version);
  bytes_.append(120, '\0');
  bytes_.append(reinterpret_cast<const char*>(footer_magic), 16);
  return bytes_;
}

AsciiWriter::AsciiWriter() { text_ = "; FBX 7.4.0 project file\n; written by mtk\n\n"; }

void AsciiWriter::open_scope() {
  Open& node = open_.back();
  if (node.scope_open) return;
  node.scope_open = true;
  text_ += " {\n";
}

void AsciiWriter::begin(std::string_view name) {
  if (!open_.empty()) open_scope();
  text_.append(open_.size(), '\t');
  text_.append(name);
  text_ += ": ";
  open_.push_back({});
}

void AsciiWriter::scope() { open_scope(); }

void AsciiWriter::end() {
  if (open_.empty()) throw Error(ErrorCode::internal, "FBX node closed twice");
  const Open node = open_.back();
  open_.pop_back();
  if (node.scope_open) {
    text_.append(open_.size(), '\t');
    text_ += "}\n";
  } else {
    text_ += '\n';
  }
}

void AsciiWriter::separate() {
  if (open_.empty() || open_.back().scope_open) throw Error(ErrorCode::internal, "FBX property outside a node's header");
  if (open_.back().properties++ > 0) text_ += ", ";
}

namespace {

template <class T>
void append_number(std::string& text, T v) {
  char buffer[64];
  auto [p, ec] = std::to_chars(buffer, buffer + sizeof buffer, v);  // shortest text that reads back the same
  text.append(buffer, p);
}

}  // namespace

void AsciiWriter::add_int16(std::int16_t v) {
  separate();
  append_number(text_, v);
}
void AsciiWriter::add_bool(bool v) {
  separate();
  text_ += v ? 'T' : 'F';
}
void AsciiWriter::add_int32(std::int32_t v) {
  separate();
  append_number(text_, v);
}
void AsciiWriter::add_int64(std::int64_t v) {
  separate();
  append_number(text_, v);
}
void AsciiWriter::add_double(double v) {
  separate();
  append_number(text_, v);
}
void AsciiWriter::add_string(std::string_view s) {
  separate();
  // Binary "Name\0\1Class" is ASCII "Class::Name"; a quote cannot be escaped in FBX text,
  // so it is written as the SDK writes it.
  std::string value;
  if (const auto at = s.find(std::string_view("\0\1", 2)); at != std::string_view::npos)
    value = std::string(s.substr(at + 2)) + "::" + std::string(s.substr(0, at));
  else
    value = std::string(s);
  text_ += '"';
  for (char c : value) {
    if (c == '"')
      text_ += "&quot;";
    else
      text_ += c;
  }
  text_ += '"';
}

template <class T>
void AsciiWriter::add_array_of(std::span<const T> values) {
  separate();
  text_ += '*';
  append_number(text_, values.size());
  open_scope();
  text_.append(open_.size(), '\t');
  text_ += "a: ";
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) text_ += ',';
    append_number(text_, values[i]);
  }
  text_ += '\n';
}
void AsciiWriter::add_array(std::span<const float> values) { add_array_of(values); }
void AsciiWriter::add_array(std::span<const double> values) { add_array_of(values); }
void AsciiWriter::add_array(std::span<const std::int32_t> values) { add_array_of(values); }
void AsciiWriter::add_array(std::span<const std::int64_t> values) { add_array_of(values); }

const std::string& AsciiWriter::finish() {
  if (!open_.empty()) throw Error(ErrorCode::internal, "FBX node left open");
  return text_;
}

}  // namespace mtk::fbx
