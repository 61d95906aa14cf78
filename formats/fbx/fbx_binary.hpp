#pragma once
// FBX node records, binary (version 7.4: 32-bit offsets) or ASCII. A node holds typed properties
// and child nodes; a record's header states where it ends, so it is patched when the node
// closes. Nodes open and close like brackets: begin(), properties, children, end().

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace mtk::fbx {

// The records of an FBX document, as the binary or the ASCII form writes them.
class RecordWriter {
 public:
  static constexpr std::uint32_t version = 7400;
  virtual ~RecordWriter() = default;

  virtual void begin(std::string_view name) = 0;
  virtual void end() = 0;
  // Gives the node begun last a scope of children even if it gets none: readers require
  // one of some nodes (an AnimationLayer, say) and see "{}" in its null record.
  virtual void scope() = 0;

  // Properties of the node begun last (before any child of it).
  virtual void add_int16(std::int16_t v) = 0;
  virtual void add_bool(bool v) = 0;
  virtual void add_int32(std::int32_t v) = 0;
  virtual void add_int64(std::int64_t v) = 0;
  virtual void add_double(double v) = 0;
  virtual void add_string(std::string_view s) = 0;  // 'S': may hold the "\0\1" name/class separator
  virtual void add_array(std::span<const float> values) = 0;
  virtual void add_array(std::span<const double> values) = 0;
  virtual void add_array(std::span<const std::int32_t> values) = 0;
  virtual void add_array(std::span<const std::int64_t> values) = 0;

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

  // Closes the top level (and, binary, appends the footer); the bytes of the whole file.
  virtual const std::string& finish() = 0;
  // Room for a document of about this many bytes, so the buffer is not regrown and copied
  // as megabytes of curves arrive.
  virtual void reserve(std::size_t bytes) = 0;

 private:
  void add(std::int32_t v) { add_int32(v); }
  void add(std::int64_t v) { add_int64(v); }
  void add(double v) { add_double(v); }
  void add(const char* s) { add_string(s); }
  void add(const std::string& s) { add_string(s); }
};

class BinaryWriter final : public RecordWriter {
 public:
  BinaryWriter();  // writes the file header

  void begin(std::string_view name) override;
  void end() override;
  void scope() override;
  void add_int16(std::int16_t v) override;
  void add_bool(bool v) override;
  void add_int32(std::int32_t v) override;
  void add_int64(std::int64_t v) override;
  void add_double(double v) override;
  void add_string(std::string_view s) override;
  void add_array(std::span<const float> values) override;
  void add_array(std::span<const double> values) override;
  void add_array(std::span<const std::int32_t> values) override;
  void add_array(std::span<const std::int64_t> values) override;
  const std::string& finish() override;
  void reserve(std::size_t bytes) override { bytes_.reserve(bytes); }

 private:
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

// ASCII FBX 7.4: "Name: property, property {" lines, children indented by tabs, arrays
// as "*count { a: v,v,... }", names as "Class::Name", numbers that read back exactly.
class AsciiWriter final : public RecordWriter {
 public:
  AsciiWriter();  // writes the header comment

  void begin(std::string_view name) override;
  void end() override;
  void scope() override;
  void add_int16(std::int16_t v) override;
  void add_bool(bool v) override;
  void add_int32(std::int32_t v) override;
  void add_int64(std::int64_t v) override;
  void add_double(double v) override;
  void add_string(std::string_view s) override;
  void add_array(std::span<const float> values) override;
  void add_array(std::span<const double> values) override;
  void add_array(std::span<const std::int32_t> values) override;
  void add_array(std::span<const std::int64_t> values) override;
  const std::string& finish() override;
  void reserve(std::size_t bytes) override { text_.reserve(bytes); }

 private:
  struct Open {
    int properties = 0;
    bool scope_open = false;  // "{" written: children, an empty scope or an array follow
  };
  void separate();
  void open_scope();
  template <class T>
  void add_array_of(std::span<const T> values);
  std::string text_;
  std::vector<Open> open_;
};

}  // namespace mtk::fbx
