#pragma once
// FBX read as its tree of node records: binary (6100-7700, 32- or 64-bit record offsets) or
// ASCII. A node has a name, typed properties and children. Nothing is copied out of the
// file's bytes: names, strings and arrays are views of them, and an array (raw, deflated,
// or ASCII text) is decoded only when asked for, so a scene's meshes cost nothing when only
// its animation is read.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace mtk::fbx {

// One property of a node. Binary types: Y int16, C/B bool, Z byte, I int32, L int64,
// F float, D double, S string, R raw bytes, f/d/i/l/b/c arrays. ASCII gives numbers as 'D' (with a
// fraction or exponent) or 'L', strings as 'S' and arrays as '*'.
struct Property {
  char type = 0;
  double number = 0;         // every scalar number, as a double
  std::int64_t integer = 0;  // every scalar number, as an integer (truncated)
  std::string_view text;     // S and R: the bytes (ASCII: between the quotes, unescaped later)
  // Arrays: element count, 1 when deflated (binary), and the stored bytes (binary) or the
  // comma-separated text (ASCII).
  std::uint64_t count = 0;
  std::uint32_t encoding = 0;
  std::string_view payload;
  std::size_t offset = 0;  // where it starts in the file, for messages

  bool is_array() const { return type == 'f' || type == 'd' || type == 'i' || type == 'l' || type == 'b' || type == 'c' || type == '*'; }
  bool is_number() const {
    return type == 'Y' || type == 'C' || type == 'B' || type == 'Z' || type == 'I' || type == 'L' || type == 'F' || type == 'D';
  }
};

struct Node {
  std::string_view name;
  std::uint32_t first_property = 0, property_count = 0;  // into Document::properties
  std::uint32_t first_child = 0, child_count = 0;        // into Document::children (node indices)
  std::size_t offset = 0;                                // byte offset (binary) or line (ASCII) of the record
};

// Deeper than this no FBX writer nests (real files use about 6 levels): a limit against
// files that would exhaust the stack or the node table.
inline constexpr int max_node_depth = 64;

class Document {
 public:
  // Parses `bytes` (the whole file). `file` names it in messages. Throws Error(bad_input)
  // on a malformed file, Error(unsupported) on a version mtk does not read.
  Document(std::string_view bytes, std::string file);

  bool binary() const { return binary_; }
  std::uint32_t version() const { return version_; }
  const std::string& file() const { return file_; }

  // The top-level nodes, then any node's children and properties.
  std::span<const std::uint32_t> roots() const { return {children_.data() + roots_begin_, roots_count_}; }
  std::span<const std::uint32_t> children(const Node& node) const { return {children_.data() + node.first_child, node.child_count}; }
  std::span<const Property> properties(const Node& node) const { return {properties_.data() + node.first_property, node.property_count}; }
  const Node& node(std::uint32_t index) const { return nodes_[index]; }

  // The first child (or top-level node, for `parent` null) with this name, or null.
  const Node* child(const Node* parent, std::string_view name) const;

  // An array property's elements, decoded (inflated when deflated, parsed when ASCII);
  // each element at most `max_elements`, else Error(bad_input) naming the node.
  std::vector<double> numbers(const Property& array, std::uint64_t max_elements) const;
  std::vector<std::int64_t> integers(const Property& array, std::uint64_t max_elements) const;
  // A string property as the file means it: ASCII escapes (&quot;) undone.
  std::string text(const Property& property) const;

  // "file: at byte N: message" (binary) or "file:line: message" (ASCII), as an Error.
  [[noreturn]] void fail(const Node& node, const std::string& message) const;

 private:
  void parse_binary(std::string_view bytes);
  void parse_ascii(std::string_view bytes);
  std::vector<unsigned char> array_bytes(const Property& array, std::size_t element_size, std::uint64_t max_elements) const;
  // numbers() and integers(): one decoder for every array type.
  template <class T>
  std::vector<T> decoded(const Property& array, std::uint64_t max_elements) const;

  std::string file_;
  bool binary_ = false;
  std::uint32_t version_ = 0;
  std::vector<Node> nodes_;
  std::vector<Property> properties_;
  std::vector<std::uint32_t> children_;
  std::uint32_t roots_begin_ = 0, roots_count_ = 0;
};

// True when `head` starts like an FBX file (binary magic, or the ASCII header comment).
bool looks_like_fbx(std::string_view head);

}  // namespace mtk::fbx
