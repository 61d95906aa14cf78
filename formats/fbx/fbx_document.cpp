#include "fbx_document.hpp"

#include <mtk/error.hpp>

#include <libdeflate.h>

#include <algorithm>
#include <charconv>
#include <cstring>

namespace mtk::fbx {
namespace {

constexpr std::string_view binary_magic("Kaydara FBX Binary  \0", 21);
constexpr std::size_t binary_header_bytes = 27;  // magic, 0x1A 0x00, version

template <class T>
T load(const char* p) {
  T value;
  std::memcpy(&value, p, sizeof(T));  // FBX is little-endian, as every machine mtk builds for
  return value;
}

std::size_t element_size(char type) {
  switch (type) {
    case 'f':
    case 'i':
      return 4;
    case 'd':
    case 'l':
      return 8;
    case 'b':
    case 'c':
      return 1;
    default:
      return 0;
  }
}

std::string at_byte(std::size_t offset) { return "at byte " + std::to_string(offset); }

}  // namespace

bool looks_like_fbx(std::string_view head) {
  if (head.substr(0, binary_magic.size()) == binary_magic) return true;
  if (head.substr(0, 3) == "\xEF\xBB\xBF") head.remove_prefix(3);
  // ASCII FBX opens with a comment naming the format, or with the header extension node.
  return head.starts_with("; FBX ") || head.find("FBXHeaderExtension:") < 512;
}

Document::Document(std::string_view bytes, std::string file) : file_(std::move(file)) {
  // The magic's text alone decides: a file whose header bytes after it were damaged is a
  // damaged binary file, not ASCII.
  if (bytes.starts_with("Kaydara FBX Binary")) {
    if (bytes.substr(0, binary_magic.size()) != binary_magic || bytes.size() < binary_header_bytes || bytes[21] != '\x1a')
      throw Error(ErrorCode::bad_input, "a binary FBX header that is damaged (the bytes after 'Kaydara FBX Binary' are not the format's)",
                  SourceLocation{file_, 0, 0});
    binary_ = true;
    parse_binary(bytes);
  } else {
    parse_ascii(bytes);
  }
}

const Node* Document::child(const Node* parent, std::string_view name) const {
  for (std::uint32_t i : parent ? children(*parent) : roots())
    if (nodes_[i].name == name) return &nodes_[i];
  return nullptr;
}

void Document::fail(const Node& node, const std::string& message) const {
  if (binary_) throw Error(ErrorCode::bad_input, at_byte(node.offset) + ": " + message, SourceLocation{file_, 0, 0});
  throw Error(ErrorCode::bad_input, message, SourceLocation{file_, static_cast<int>(node.offset), 0});
}

// ---------------------------------------------------------------------------------------
// Binary: records of (end offset, property count, property bytes, name), then properties,
// then children ended by a null record. From 7500 on the three header fields are 64-bit.

void Document::parse_binary(std::string_view bytes) {
  const auto bad = [&](std::size_t at, const std::string& message) -> void {
    throw Error(ErrorCode::bad_input, at_byte(at) + ": " + message, SourceLocation{file_, 0, 0});
  };
  if (bytes.size() < binary_header_bytes) bad(bytes.size(), "the file ends inside the binary FBX header");
  if (bytes[22] != 0)
    throw Error(ErrorCode::unsupported, "big-endian binary FBX (mtk reads the little-endian files every current writer makes)",
                SourceLocation{file_, 0, 0});
  version_ = load<std::uint32_t>(bytes.data() + 23);
  if (version_ < 6100 || version_ >= 8000)
    throw Error(ErrorCode::unsupported, "binary FBX version " + std::to_string(version_) + " (mtk reads 6100 to 7700)",
                SourceLocation{file_, 0, 0});
  const bool wide = version_ >= 7500;
  const std::size_t header = wide ? 25 : 13;
  const char* data = bytes.data();
  const std::size_t size = bytes.size();

  const auto read_field = [&](std::size_t at) -> std::uint64_t {
    return wide ? load<std::uint64_t>(data + at) : load<std::uint32_t>(data + at);
  };

  // Returns the node's index, or UINT32_MAX at a null record (the list's end). `limit`:
  // where the enclosing record ends.
  std::vector<std::uint32_t> pending;  // child indices waiting to be placed, a stack of lists
  const auto parse_list = [&](auto& self, std::size_t& at, std::size_t limit, int depth) -> std::pair<std::uint32_t, std::uint32_t> {
    const std::size_t mark = pending.size();
    while (at < limit) {
      if (limit - at < header) {
        // Files end their top-level list with a null record and a footer; a writer that
        // leaves the null record out may end in a few zero bytes. Anything else is a cut.
        if (depth == 0 && std::all_of(data + at, data + limit, [](char c) { return c == 0; })) break;
        bad(at, "the file ends inside a node record (cut short?)");
      }
      const std::uint64_t end = read_field(at);
      const std::uint64_t property_count = read_field(at + (wide ? 8 : 4));
      const std::uint64_t property_bytes = read_field(at + (wide ? 16 : 8));
      const auto name_length = static_cast<unsigned char>(data[at + header - 1]);
      std::uint64_t end_of_record = end;
      if (end == 0) {
        if (property_count == 0 && property_bytes == 0 && name_length == 0) {  // null record: the list ends
          at += header;
          break;
        }
        // A record whose end was never written (some FBX SDK versions): it ends after its
        // properties and has no children.
        if (property_bytes > limit - at) bad(at, "a node's properties run past its parent");
        end_of_record = at + header + name_length + property_bytes;
      }
      const std::uint64_t end_at = end_of_record;
      if (end_at < at + header) bad(at, "a node record ends at byte " + std::to_string(end_at) + ", inside its own header");
      if (end_at > limit)
        bad(at,
            "a node record ends at byte " + std::to_string(end_at) + ", outside its parent (which ends at " + std::to_string(limit) + ")");
      if (depth >= max_node_depth) bad(at, "nodes are nested more than " + std::to_string(max_node_depth) + " deep");
      const std::size_t record = at;
      std::size_t p = at + header;
      if (name_length > end_at - p) bad(record, "a node's name runs past its record");
      Node node;
      node.offset = record;
      node.name = bytes.substr(p, name_length);
      p += name_length;
      if (property_bytes > end_at - p) bad(record, "the properties of '" + printable(node.name) + "' run past its record");
      const std::size_t properties_end = p + property_bytes;
      if (property_count > property_bytes) bad(record, "'" + printable(node.name) + "' states more properties than its bytes hold");
      node.first_property = static_cast<std::uint32_t>(properties_.size());
      node.property_count = static_cast<std::uint32_t>(property_count);
      for (std::uint64_t k = 0; k < property_count; ++k) {
        if (p >= properties_end) bad(p, "property " + std::to_string(k + 1) + " of '" + printable(node.name) + "' is missing");
        Property value;
        value.offset = p;
        value.type = data[p++];
        const std::size_t left = properties_end - p;
        const auto need = [&](std::size_t n) {
          if (left < n) bad(value.offset, "a property of '" + printable(node.name) + "' is cut off");
        };
        switch (value.type) {
          case 'Y':
            need(2);
            value.integer = load<std::int16_t>(data + p), p += 2;
            value.number = static_cast<double>(value.integer);
            break;
          case 'C':
          case 'B':
          case 'Z':  // one-byte numbers (bool, byte)
            need(1);
            value.integer = static_cast<unsigned char>(data[p]), p += 1;  // a bool (nonzero), or a 6.x key mode letter
            value.number = static_cast<double>(value.integer);
            break;
          case 'I':
            need(4);
            value.integer = load<std::int32_t>(data + p), p += 4;
            value.number = static_cast<double>(value.integer);
            break;
          case 'L':
            need(8);
            value.integer = load<std::int64_t>(data + p), p += 8;
            value.number = static_cast<double>(value.integer);
            break;
          case 'F':
            need(4);
            value.number = load<float>(data + p), p += 4;
            break;
          case 'D':
            need(8);
            value.number = load<double>(data + p), p += 8;
            break;
          case 'S':
          case 'R': {
            need(4);
            const std::uint32_t length = load<std::uint32_t>(data + p);
            p += 4;
            if (length > left - 4) bad(value.offset, "a string of '" + printable(node.name) + "' runs past its node");
            value.text = bytes.substr(p, length);
            p += length;
            break;
          }
          case 'f':
          case 'd':
          case 'l':
          case 'i':
          case 'b':
          case 'c': {
            need(12);
            value.count = load<std::uint32_t>(data + p);
            value.encoding = load<std::uint32_t>(data + p + 4);
            const std::uint32_t stored = load<std::uint32_t>(data + p + 8);
            p += 12;
            if (stored > left - 12) bad(value.offset, "an array of '" + printable(node.name) + "' runs past its node");
            if (value.encoding > 1)
              bad(value.offset, "an array of '" + printable(node.name) + "' has unknown encoding " + std::to_string(value.encoding));
            if (value.encoding == 0 && stored != value.count * element_size(value.type))
              bad(value.offset, "an array of '" + printable(node.name) + "' states " + std::to_string(value.count) +
                                    " elements but holds " + std::to_string(stored) + " bytes");
            value.payload = bytes.substr(p, stored);
            p += stored;
            break;
          }
          default:
            bad(value.offset,
                "unknown property type " + printable(std::string_view(&value.type, 1)) + " in '" + printable(node.name) + "'");
        }
        properties_.push_back(value);
      }
      if (p != properties_end) bad(p, "the properties of '" + printable(node.name) + "' do not fill the bytes stated for them");
      at = p;
      const auto [first, count] = self(self, at, end_at, depth + 1);
      if (at != end_at) bad(at, "the children of '" + printable(node.name) + "' do not end where its record does");
      node.first_child = first;
      node.child_count = count;
      pending.push_back(static_cast<std::uint32_t>(nodes_.size()));
      nodes_.push_back(node);
      at = end_at;
    }
    // This list's nodes, placed together so a node's children are one span.
    const auto first = static_cast<std::uint32_t>(children_.size());
    children_.insert(children_.end(), pending.begin() + static_cast<std::ptrdiff_t>(mark), pending.end());
    const auto count = static_cast<std::uint32_t>(pending.size() - mark);
    pending.resize(mark);
    return {first, count};
  };
  std::size_t at = binary_header_bytes;
  const auto [first, count] = parse_list(parse_list, at, size, 0);
  roots_begin_ = first;
  roots_count_ = count;
}

// ---------------------------------------------------------------------------------------
// ASCII: "Name: value, value, ... {" with children up to the matching "}", ';' comments,
// arrays as "*N { a: v,v,... }" (7.x) or long comma-separated lists (6.x).

void Document::parse_ascii(std::string_view text) {
  std::size_t at = 0;
  int line = 1;
  if (text.substr(0, 3) == "\xEF\xBB\xBF") at = 3;
  const auto bad = [&](const std::string& message) -> void { throw Error(ErrorCode::bad_input, message, SourceLocation{file_, line, 0}); };
  // Skips blanks and comments; stops at a newline only when `lines` is false.
  const auto skip = [&](bool lines) {
    while (at < text.size()) {
      const char c = text[at];
      if (c == '\n') {
        if (!lines) return;
        ++line;
        ++at;
      } else if (c == ' ' || c == '\t' || c == '\r') {
        ++at;
      } else if (c == ';') {
        while (at < text.size() && text[at] != '\n') ++at;
      } else {
        return;
      }
    }
  };
  const auto is_name_char = [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '|' || c == '-' || c == '.';
  };

  std::vector<std::uint32_t> pending;
  const auto parse_list = [&](auto& self, int depth) -> std::pair<std::uint32_t, std::uint32_t> {
    const std::size_t mark = pending.size();
    while (true) {
      skip(true);
      if (at >= text.size()) {
        if (depth > 0) bad("the file ends inside a node's children (a '}' is missing)");
        break;
      }
      if (text[at] == '}') {
        if (depth == 0) bad("a '}' closes nothing");
        ++at;
        break;
      }
      if (depth >= max_node_depth) bad("nodes are nested more than " + std::to_string(max_node_depth) + " deep");
      const std::size_t name_begin = at;
      while (at < text.size() && is_name_char(text[at])) ++at;
      if (at == name_begin || at >= text.size() || text[at] != ':')
        bad("expected a node name and ':', found '" +
            printable(text.substr(name_begin, std::min<std::size_t>(20, text.size() - name_begin))) + "'");
      Node node;
      node.offset = static_cast<std::size_t>(line);
      node.name = text.substr(name_begin, at - name_begin);
      ++at;
      node.first_property = static_cast<std::uint32_t>(properties_.size());
      bool children = false;
      while (true) {
        skip(false);
        if (at < text.size() && text[at] == '\n') {
          // 6.x writers continue long lists on the next line, starting it with a comma
          // ("0,1,\n ,2,3"), or put a node's values all on the line after its name.
          std::size_t next = at + 1;
          while (next < text.size() && (text[next] == ' ' || text[next] == '\t' || text[next] == '\r')) ++next;
          const char first = next < text.size() ? text[next] : '\0';
          const bool number_next = (first >= '0' && first <= '9') || first == '-' || first == '+' || first == '.';
          if (first == ',' || (number_next && properties_.size() == node.first_property)) {
            ++line;
            at = next;
            if (first == ',') ++at;
            continue;
          }
        }
        if (at >= text.size() || text[at] == '\n') break;
        const char c = text[at];
        if (c == '{') {
          ++at;
          children = true;
          break;
        }
        Property value;
        value.offset = static_cast<std::size_t>(line);
        if (c == '"') {
          const std::size_t begin = ++at;
          while (at < text.size() && text[at] != '"' && text[at] != '\n') ++at;
          if (at >= text.size() || text[at] != '"') bad("a string is not closed on its line");
          value.type = 'S';
          value.text = text.substr(begin, at - begin);
          ++at;
        } else if (c == '*') {  // "*N {" a: values "}"
          ++at;
          const std::size_t begin = at;
          while (at < text.size() && text[at] >= '0' && text[at] <= '9') ++at;
          if (std::from_chars(text.data() + begin, text.data() + at, value.count).ec != std::errc{})
            bad("an array's length is not a number");
          skip(false);
          if (at >= text.size() || text[at] != '{') bad("expected '{' after an array's length");
          ++at;
          skip(true);
          if (text.substr(at, 2) == "a:") {
            at += 2;
          } else if (at < text.size() && text[at] != '}') {
            bad("expected 'a:' and the array's values");
          }
          const std::size_t values_begin = at;
          while (at < text.size() && text[at] != '}') {
            if (text[at] == '\n') ++line;
            ++at;
          }
          if (at >= text.size()) bad("an array is not closed with '}'");
          value.type = '*';
          value.payload = text.substr(values_begin, at - values_begin);
          ++at;
        } else {
          const std::size_t begin = at;
          while (at < text.size() && text[at] != ',' && text[at] != '\n' && text[at] != '{' && text[at] != ' ' && text[at] != '\t' &&
                 text[at] != '\r')
            ++at;
          const std::string_view token = text.substr(begin, at - begin);
          double number = 0;
          const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), number);
          if (ec == std::errc{} && end == token.data() + token.size()) {
            const bool real = token.find_first_of(".eE") != std::string_view::npos;
            value.type = real ? 'D' : 'L';
            value.number = number;
            if (!real)
              std::from_chars(token.data(), token.data() + token.size(), value.integer);
            else
              value.integer = number >= -9.2e18 && number <= 9.2e18 ? static_cast<std::int64_t>(number) : 0;
          } else {
            value.type = 'S';  // a bare word: T, Y, W...
            value.text = token;
          }
        }
        properties_.push_back(value);
        skip(false);
        if (at < text.size() && text[at] == ',') {
          ++at;
          skip(false);
          if (at < text.size() && text[at] == '\n') {  // a list that goes on on the next line
            ++line;
            ++at;
          }
        }
      }
      node.property_count = static_cast<std::uint32_t>(properties_.size() - node.first_property);
      if (children) {
        const auto [first, count] = self(self, depth + 1);
        node.first_child = first;
        node.child_count = count;
      } else {
        node.first_child = static_cast<std::uint32_t>(children_.size());
      }
      pending.push_back(static_cast<std::uint32_t>(nodes_.size()));
      nodes_.push_back(node);
    }
    const auto first = static_cast<std::uint32_t>(children_.size());
    children_.insert(children_.end(), pending.begin() + static_cast<std::ptrdiff_t>(mark), pending.end());
    const auto count = static_cast<std::uint32_t>(pending.size() - mark);
    pending.resize(mark);
    return {first, count};
  };
  const auto [first, count] = parse_list(parse_list, 0);
  roots_begin_ = first;
  roots_count_ = count;
  if (nodes_.empty()) bad("no FBX nodes in the file");
  // The version is the header's FBXVersion (7.x) or its FBXHeaderVersion era (6.x).
  if (const Node* header = child(nullptr, "FBXHeaderExtension"))
    if (const Node* v = child(header, "FBXVersion"); v && v->property_count > 0)
      version_ = static_cast<std::uint32_t>(std::clamp<std::int64_t>(properties(*v)[0].integer, 0, 1000000));
}

// ---------------------------------------------------------------------------------------
// Arrays

std::vector<unsigned char> Document::array_bytes(const Property& array, std::size_t size, std::uint64_t max_elements) const {
  const auto bad = [&](const std::string& message) -> void {
    throw Error(ErrorCode::bad_input, at_byte(array.offset) + ": " + message, SourceLocation{file_, 0, 0});
  };
  if (array.count > max_elements)
    bad("an array of " + std::to_string(array.count) + " elements, more than the " + std::to_string(max_elements) +
        " the memory budget allows");
  std::vector<unsigned char> out(static_cast<std::size_t>(array.count) * size);
  if (array.encoding == 0) {
    if (!out.empty()) std::memcpy(out.data(), array.payload.data(), out.size());
    return out;
  }
  // Deflated (zlib format). The stated element count bounds what is inflated: a small
  // stream that would inflate past it is refused, not followed. libdeflate inflates the
  // whole buffer at once, several times faster than zlib's streaming.
  struct Decompressor {
    libdeflate_decompressor* d = libdeflate_alloc_decompressor();
    ~Decompressor() { libdeflate_free_decompressor(d); }
  };
  thread_local Decompressor decompressor;
  if (!decompressor.d) throw Error(ErrorCode::internal, "libdeflate: cannot allocate a decompressor");
  std::size_t produced = 0;
  const libdeflate_result result =
      libdeflate_zlib_decompress(decompressor.d, array.payload.data(), array.payload.size(), out.data(), out.size(), &produced);
  if (result == LIBDEFLATE_INSUFFICIENT_SPACE)
    bad("a deflated array inflates to more than its " + std::to_string(array.count) + " elements");
  if (result != LIBDEFLATE_SUCCESS) bad("a deflated array is damaged (not a complete zlib stream, or its checksum is wrong)");
  if (produced != out.size())
    bad("a deflated array holds " + std::to_string(produced / size) + " elements, not the " + std::to_string(array.count) + " stated");
  return out;
}

namespace {

// The comma-separated numbers of an ASCII array.
template <class T>
std::vector<T> ascii_values(std::string_view text, std::uint64_t stated, std::uint64_t max_elements, const std::string& file,
                            std::size_t line) {
  const auto bad = [&](const std::string& message) -> void {
    throw Error(ErrorCode::bad_input, message, SourceLocation{file, static_cast<int>(line), 0});
  };
  if (stated > max_elements)
    bad("an array of " + std::to_string(stated) + " elements, more than the " + std::to_string(max_elements) + " the memory budget allows");
  std::vector<T> out;
  out.reserve(static_cast<std::size_t>(stated));
  std::size_t at = 0;
  while (true) {
    while (at < text.size() && (text[at] == ' ' || text[at] == '\t' || text[at] == '\r' || text[at] == '\n')) ++at;
    if (at >= text.size()) break;
    std::size_t end = at;
    while (end < text.size() && text[end] != ',' && text[end] != ' ' && text[end] != '\n' && text[end] != '\r' && text[end] != '\t') ++end;
    double v = 0;
    if (std::from_chars(text.data() + at, text.data() + end, v).ptr != text.data() + end)
      bad("'" + printable(text.substr(at, std::min<std::size_t>(end - at, 20))) + "' in an array is not a number");
    if (out.size() >= max_elements)
      bad("an array holds more than the " + std::to_string(max_elements) + " elements the memory budget allows");
    if constexpr (std::is_integral_v<T>) {
      if (!(v >= -9.2e18 && v <= 9.2e18)) bad("an integer in an array is out of range");
      std::int64_t i = 0;
      if (std::from_chars(text.data() + at, text.data() + end, i).ptr == text.data() + end)
        out.push_back(static_cast<T>(i));
      else
        out.push_back(static_cast<T>(v));
    } else {
      out.push_back(static_cast<T>(v));
    }
    at = end;
    while (at < text.size() && (text[at] == ' ' || text[at] == '\t' || text[at] == '\r' || text[at] == '\n')) ++at;
    if (at < text.size() && text[at] == ',') ++at;
  }
  if (out.size() != stated) bad("an array states " + std::to_string(stated) + " elements but holds " + std::to_string(out.size()));
  return out;
}

template <class T, class Out>
void widen(const std::vector<unsigned char>& bytes, std::vector<Out>& out) {
  out.resize(bytes.size() / sizeof(T));
  for (std::size_t k = 0; k < out.size(); ++k)
    out[k] = static_cast<Out>(load<T>(reinterpret_cast<const char*>(bytes.data()) + k * sizeof(T)));
}

}  // namespace

template <class T>
std::vector<T> Document::decoded(const Property& array, std::uint64_t max_elements) const {
  if (array.type == '*') return ascii_values<T>(array.payload, array.count, max_elements, file_, array.offset);
  std::vector<T> out;
  switch (array.type) {
    case 'f':
    case 'd':
      // Real arrays are numbers, never integers (a time or an index stored as a float).
      if constexpr (std::is_integral_v<T>) break;
      if (array.type == 'f')
        widen<float>(array_bytes(array, 4, max_elements), out);
      else
        widen<double>(array_bytes(array, 8, max_elements), out);
      return out;
    case 'i':
      widen<std::int32_t>(array_bytes(array, 4, max_elements), out);
      return out;
    case 'l':
      widen<std::int64_t>(array_bytes(array, 8, max_elements), out);
      return out;
    case 'b':
    case 'c':
      widen<std::uint8_t>(array_bytes(array, 1, max_elements), out);
      return out;
    default:
      if (array.is_number()) return {std::is_integral_v<T> ? static_cast<T>(array.integer) : static_cast<T>(array.number)};
      break;
  }
  throw Error(ErrorCode::bad_input,
              at_byte(array.offset) + (std::is_integral_v<T> ? ": expected an array of integers" : ": expected an array of numbers"),
              SourceLocation{file_, 0, 0});
}

std::vector<double> Document::numbers(const Property& array, std::uint64_t max_elements) const {
  return decoded<double>(array, max_elements);
}

std::vector<std::int64_t> Document::integers(const Property& array, std::uint64_t max_elements) const {
  return decoded<std::int64_t>(array, max_elements);
}

std::string Document::text(const Property& property) const {
  std::string out(property.text);
  if (binary_) return out;
  // ASCII writers escape the quote (and some the ampersand) as XML-like entities.
  std::size_t at = 0;
  while ((at = out.find('&', at)) != std::string::npos) {
    if (out.compare(at, 6, "&quot;") == 0)
      out.replace(at, 6, "\"");
    else if (out.compare(at, 5, "&amp;") == 0)
      out.replace(at, 5, "&");
    ++at;
  }
  return out;
}

}  // namespace mtk::fbx
