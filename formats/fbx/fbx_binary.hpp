#pragma once
// Binary FBX node records (version 7.4: 32-bit offsets). A node holds typed properties
// and child nodes; a record's header states where it ends, so it is patched when the node
// closes. Nodes open and close like brackets: begin(), properties, children, end().

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace mtk::fbx {

class BinaryWriter {
 public:
  static constexpr std::uint32_t version = 7400;

  BinaryWriter();  // writes the file header

  void begin(std::string_view name);
  void end();
  // Gives the node begun last a scope of children even if it gets none: readers require
  // one of some nodes (an AnimationLayer, say) and see "{}" in its null record.
  void scope();

  // Properties of the node begun last (before any child of it).
  void add_int16(std::int16_t v);
  void add_bool(bool v);
  void add_int32(std::int32_t v);
  void add_int64(std::int64_t v);
  void add_double(double v);
  void add_string(std::string_view s);  // 'S': may hold the "\0\1" name/class separator
  void add_raw(std::span<const unsigned char> bytes);
  void add_array(std::span<const float> values);
  void add_array(std::span<const double> values);
  void add_array(std::span<const std::int32_t> values);
  void add_array(std::span<const std::int64_t> values);

  // A node with only properties, in one call: node("Version", 232).
  template <class... Values>
  void node(std::string_view name, const Values&... values) {
    begin(name);
    (add(values), ...);
    end();
  }

  // A node holding one array: array_node("KeyTime", times).
  template <class T>
  void array_node(std::string_view name, std::span<const T> values) {
    begin(name);
    add_array(values);
    end();
  }

  // Closes the top level and appends the footer; the bytes of the whole file.
  const std::string& finish();

 private:
  void add(std::int32_t v) { add_int32(v); }
  void add(std::int64_t v) { add_int64(v); }
  void add(double v) { add_double(v); }
  void add(const char* s) { add_string(s); }
  void add(const std::string& s) { add_string(s); }
  void property_header(char type);
  void close_properties();
  template <class T>
  void put(T value);
  template <class T>
  void add_array_of(char type, std::span<const T> values);

  struct Open {
    std::size_t header;  // where the record starts
    std::uint32_t properties = 0;
    std::size_t properties_begin = 0;
    bool properties_closed = false;
    bool has_children = false;
  };
  std::string bytes_;
  std::vector<Open> open_;
};

}  // namespace mtk::fbx
