#include "structure_checks.hpp"

#include <mtk/detail/nesting.hpp>
#include <mtk/error.hpp>

#include <cctype>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <zlib.h>

namespace mtk::assimp {

namespace {

[[noreturn]] void refuse(const std::string& why, const std::string& file) { throw Error(ErrorCode::bad_input, why, SourceLocation{file}); }

[[noreturn]] void too_deep(const char* what, std::size_t at, const std::string& file) {
  refuse(std::string(what) + " nest deeper than " + std::to_string(max_text_nesting) + " levels (at byte " + std::to_string(at) +
             "): no real file does, and Assimp's recursive parser would run out of stack",
         file);
}

void check_unpacked(double bytes, double budget_bytes, const char* what, const std::string& file, const std::string& how_to_raise) {
  if (budget_bytes > 0 && bytes > budget_bytes)
    refuse(std::string(what) + " unpack to " + std::to_string(static_cast<long long>(std::ceil(bytes / 1e6))) +
               " MB, over the memory budget of " + std::to_string(static_cast<long long>(budget_bytes / 1e6)) + " MB; raise it with " +
               how_to_raise,
           file);
}

template <class T>
T little(std::string_view bytes, std::size_t at) {
  T v{};
  std::memcpy(&v, bytes.data() + at, sizeof v);
  return v;
}

// ---- FBX --------------------------------------------------------------------------------

void check_binary_fbx(std::string_view bytes, const std::string& file, double budget_bytes, const std::string& how_to_raise) {
  auto fail = [&](const std::string& why, std::size_t at) { refuse("broken binary FBX at byte " + std::to_string(at) + ": " + why, file); };
  if (bytes.size() < 27) fail("the header is cut short", bytes.size());
  const bool wide = little<std::uint32_t>(bytes, 23) >= 7500;  // 64-bit record offsets from FBX 7.5
  const std::size_t word = wide ? 8 : 4;
  const std::size_t sentinel = 3 * word + 1;
  auto read_word = [&](std::size_t at) -> std::uint64_t {
    return wide ? little<std::uint64_t>(bytes, at) : little<std::uint32_t>(bytes, at);
  };
  double unpacked = 0;
  struct KeyTimes {
    std::size_t at;  // the array's header
    std::size_t record;
  };
  std::vector<KeyTimes> key_times;
  // The end offsets of the records whose nested lists are open.
  std::vector<std::uint64_t> open;
  std::size_t at = 27;
  while (at < bytes.size()) {
    // A nested list ends with a sentinel record just before its parent's end.
    if (!open.empty() && at + sentinel >= open.back()) {
      at = static_cast<std::size_t>(open.back());
      open.pop_back();
      continue;
    }
    if (bytes.size() - at < 3 * word + 1) fail("a record header is cut short", at);
    const std::uint64_t end = read_word(at);
    if (end == 0) {
      if (open.empty()) break;  // the top-level list ends; a footer follows
      fail("an empty record inside a nested list", at);
    }
    const std::uint64_t limit = open.empty() ? bytes.size() : open.back() - sentinel;
    if (end > limit || end <= at) fail("a record ends outside its parent", at);
    const std::uint64_t properties = read_word(at + word);
    const std::uint64_t property_bytes = read_word(at + 2 * word);
    const std::size_t name_length = static_cast<unsigned char>(bytes[at + 3 * word]);
    std::size_t cursor = at + 3 * word + 1 + name_length;
    const bool is_key_time = cursor <= end && bytes.substr(at + 3 * word + 1, name_length) == "KeyTime";
    if (cursor > end || property_bytes > end - cursor) fail("the properties run past the record", at);
    const std::size_t properties_end = cursor + static_cast<std::size_t>(property_bytes);
    for (std::uint64_t p = 0; p < properties; ++p) {
      if (cursor >= properties_end) fail("more properties than the property list holds", cursor);
      const char type = bytes[cursor++];
      std::size_t size = 0;
      switch (type) {
        case 'Y':
          size = 2;
          break;
        case 'C':
          size = 1;
          break;
        case 'I':
        case 'F':
          size = 4;
          break;
        case 'D':
        case 'L':
          size = 8;
          break;
        case 'S':
        case 'R':
          if (properties_end - cursor < 4) fail("a string property is cut short", cursor);
          size = 4 + little<std::uint32_t>(bytes, cursor);
          break;
        case 'f':
        case 'd':
        case 'l':
        case 'i':
        case 'b':
        case 'c': {
          if (properties_end - cursor < 12) fail("an array property is cut short", cursor);
          const double stride = (type == 'd' || type == 'l') ? 8 : (type == 'f' || type == 'i') ? 4 : 1;
          if (is_key_time && type == 'l') key_times.push_back({cursor, at});
          unpacked += stride * little<std::uint32_t>(bytes, cursor);
          size = 12 + static_cast<std::size_t>(little<std::uint32_t>(bytes, cursor + 8));
          break;
        }
        default:
          fail(std::string("a property of unknown type '") + (std::isprint(static_cast<unsigned char>(type)) ? type : '?') + "'",
               cursor - 1);
      }
      if (size > properties_end - cursor) fail("a property runs past the property list", cursor);
      cursor += size;
    }
    if (cursor != properties_end) fail("the property list has bytes no property holds", cursor);
    if (properties_end < end) {
      if (end - properties_end < sentinel) fail("a nested list without its end record", properties_end);
      open.push_back(end);
      if (open.size() > static_cast<std::size_t>(max_text_nesting)) too_deep("FBX records", at, file);
      at = properties_end;
    } else {
      at = static_cast<std::size_t>(end);
    }
  }
  check_unpacked(unpacked, budget_bytes, "its arrays", file, how_to_raise);
  // Key times must grow: Assimp merges every curve's times into one sorted list, so one
  // that wraps would read as other rotations without a word.
  std::vector<std::int64_t> times;
  for (const KeyTimes& k : key_times) {
    const std::uint32_t count = little<std::uint32_t>(bytes, k.at), encoding = little<std::uint32_t>(bytes, k.at + 4),
                        stored = little<std::uint32_t>(bytes, k.at + 8);
    times.assign(count, 0);
    const std::string_view data = bytes.substr(k.at + 12, stored);
    if (encoding == 0) {
      if (stored != 8u * count) fail("a KeyTime array whose size is not its count's", k.at);
      std::memcpy(times.data(), data.data(), data.size());
    } else {
      uLongf size = static_cast<uLongf>(8u * count);
      if (uncompress(reinterpret_cast<Bytef*>(times.data()), &size, reinterpret_cast<const Bytef*>(data.data()),
                     static_cast<uLong>(data.size())) != Z_OK ||
          size != 8u * count)
        fail("a KeyTime array that does not inflate to its count", k.at);
    }
    for (std::size_t t = 1; t < times.size(); ++t)
      if (times[t] < times[t - 1])
        fail("the key times of the curve at byte " + std::to_string(k.record) + " go back at key " + std::to_string(t) + " (" +
                 std::to_string(times[t - 1]) + " then " + std::to_string(times[t]) + " ticks): broken or wrapped key times",
             k.at);
  }
}

// The numbers of an ASCII FBX KeyTime ("KeyTime: *3 { a: 0,1924423250,3848846500 }"), which
// must grow, as in the binary form.
void check_ascii_key_times(std::string_view text, std::size_t at, const std::string& file) {
  const std::size_t open = text.find('{', at), close = text.find('}', at);
  if (open == std::string_view::npos || close == std::string_view::npos || close < open) return;
  const std::size_t values = text.find("a:", open);
  if (values == std::string_view::npos || values > close) return;
  long long previous = LLONG_MIN;
  std::size_t k = 0;
  for (std::size_t i = values + 2; i < close; ++k) {
    while (i < close && (text[i] == ' ' || text[i] == ',' || text[i] == '\t' || text[i] == '\r' || text[i] == '\n')) ++i;
    if (i >= close) break;
    char* end = nullptr;
    const std::string number(text.substr(i, std::min<std::size_t>(32, close - i)));
    const long long v = std::strtoll(number.c_str(), &end, 10);
    if (end == number.c_str()) return;
    if (v < previous)
      refuse("the key times at byte " + std::to_string(at) + " go back at key " + std::to_string(k) + " (" + std::to_string(previous) +
                 " then " + std::to_string(v) + " ticks): broken or wrapped key times",
             file);
    previous = v;
    i += static_cast<std::size_t>(end - number.c_str());
  }
}

// ASCII FBX: braces outside "strings", ';' to the end of a line a comment.
void check_ascii_fbx(std::string_view text, const std::string& file) {
  int depth = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == 'K' && text.compare(i, 8, "KeyTime:") == 0 && (i == 0 || !std::isalnum(static_cast<unsigned char>(text[i - 1])))) {
      check_ascii_key_times(text, i + 8, file);
      continue;
    }
    if (c == '"') {
      const std::size_t close = text.find('"', i + 1);
      if (close == std::string_view::npos) return;
      i = close;
    } else if (c == ';') {
      const std::size_t eol = text.find_first_of("\r\n", i);
      if (eol == std::string_view::npos) return;
      i = eol;
    } else if (c == '{') {
      if (++depth > max_text_nesting) too_deep("FBX braces", i, file);
    } else if (c == '}' && depth > 0) {
      --depth;
    }
  }
}

// ---- DirectX .x ---------------------------------------------------------------------------

// Assimp's text tokenizer: a token starts after white space; there '//' or '#' starts a
// comment to the end of the line; ';', ',', '{' and '}' are tokens of their own; quotes
// are nothing special to it.
void check_text_x(std::string_view text, const std::string& file) {
  int depth = 0;
  std::size_t i = 0;
  const std::size_t n = text.size();
  while (i < n) {
    while (i < n && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
    if (i >= n) break;
    if ((text[i] == '/' && i + 1 < n && text[i + 1] == '/') || text[i] == '#') {
      while (i < n && text[i] != '\n' && text[i] != '\r') ++i;
      continue;
    }
    const char c = text[i];
    if (c == ';' || c == ',' || c == '{' || c == '}') {
      if (c == '{' && ++depth > max_text_nesting) too_deep(".x braces", i, file);
      if (c == '}' && depth > 0) --depth;
      ++i;
      continue;
    }
    while (i < n && !std::isspace(static_cast<unsigned char>(text[i])) && text[i] != ';' && text[i] != ',' && text[i] != '{' &&
           text[i] != '}')
      ++i;
  }
}

// Assimp's binary tokens: a 16-bit code, then what the code carries.
void check_binary_x(std::string_view bytes, std::size_t float_bytes, const std::string& file) {
  int depth = 0;
  std::size_t i = 0;
  while (bytes.size() - i >= 2) {
    const unsigned token = little<std::uint16_t>(bytes, i);
    i += 2;
    auto skip_counted = [&](std::size_t per_item, std::size_t extra) {
      if (bytes.size() - i < 4) return false;
      const double skip =
          4.0 + static_cast<double>(little<std::uint32_t>(bytes, i)) * static_cast<double>(per_item) + static_cast<double>(extra);
      if (skip > static_cast<double>(bytes.size() - i)) return false;
      i += static_cast<std::size_t>(skip);
      return true;
    };
    bool more = true;
    switch (token) {
      case 1:
        more = skip_counted(1, 0);
        break;  // name
      case 2:
        more = skip_counted(1, 2);
        break;  // string and its terminator
      case 3:
        more = bytes.size() - i >= 4 && (i += 4, true);
        break;  // integer
      case 5:
        more = bytes.size() - i >= 16 && (i += 16, true);
        break;  // GUID
      case 6:
        more = skip_counted(4, 0);
        break;  // integer list
      case 7:
        more = skip_counted(float_bytes, 0);
        break;  // float list
      case 0x0a:
        if (++depth > max_text_nesting) too_deep(".x braces", i - 2, file);
        break;
      case 0x0b:
        if (depth > 0) --depth;
        break;
      default:
        break;
    }
    if (!more) return;  // Assimp's tokenizer ends there too
  }
}

}  // namespace

void check_fbx(std::string_view bytes, const std::string& file, double budget_bytes, const std::string& how_to_raise) {
  if (bytes.size() >= 18 && bytes.substr(0, 18) == "Kaydara FBX Binary") return check_binary_fbx(bytes, file, budget_bytes, how_to_raise);
  check_ascii_fbx(bytes, file);
}

void check_x(std::string_view bytes, const std::string& file, double budget_bytes, const std::string& how_to_raise) {
  if (bytes.size() < 16 || bytes.substr(0, 4) != "xof ") return;  // Assimp refuses it
  const std::string_view kind = bytes.substr(8, 4);
  const std::size_t float_bytes = bytes.substr(12, 4) == "0064" ? 8 : 4;
  if (kind == "tzip" || kind == "bzip") {
    // Assimp reserves 32,786 bytes per MSZIP block before inflating any, whatever the
    // block holds: count them first (a block header is 4 bytes).
    double blocks = 0;
    for (std::size_t at = 16 + 6; at + 3 < bytes.size() - 1;) {
      const std::size_t size = little<std::uint16_t>(bytes, at);
      blocks += 1;
      at += 4 + size;
    }
    check_unpacked(blocks * 32786.0, budget_bytes, "its compressed blocks", file, how_to_raise);
    return;  // the nesting of what they inflate to is left to the isolated read
  }
  if (kind == "bin ") return check_binary_x(bytes.substr(16), float_bytes, file);
  check_text_x(bytes.substr(16), file);
}

void check_b3d(std::string_view bytes, const std::string& file) {
  // Chunks are a 4-byte tag and a 32-bit length; a NODE holds a name, 40 bytes of
  // transform and then its child chunks, a BB3D its version and then chunks.
  struct Open {
    std::size_t end;
  };
  std::vector<Open> open;
  std::size_t at = 0;
  auto enter = [&](std::size_t content, std::size_t end) {
    open.push_back({end});
    if (open.size() > static_cast<std::size_t>(max_text_nesting)) too_deep("B3D chunks", at, file);
    at = content;
  };
  const std::size_t size = bytes.size();
  if (size < 8 || bytes.substr(0, 4) != "BB3D") return;
  while (true) {
    while (!open.empty() && at + 8 > open.back().end) {
      at = open.back().end;
      open.pop_back();
    }
    const std::size_t limit = open.empty() ? size : open.back().end;
    if (at + 8 > limit) return;
    const std::string_view tag = bytes.substr(at, 4);
    const std::size_t length = little<std::uint32_t>(bytes, at + 4);
    const std::size_t end = length > limit - at - 8 ? limit : at + 8 + length;
    if (tag == "BB3D") {
      enter(std::min(at + 12, end), end);
    } else if (tag == "NODE") {
      const std::size_t name_end = bytes.find('\0', at + 8);
      if (name_end == std::string_view::npos || name_end + 1 + 40 > end) {
        at = end;
        continue;
      }
      enter(name_end + 1 + 40, end);
    } else {
      at = end;
    }
    if (open.empty() && at >= size) return;
  }
}

void check_opengex(std::string_view text, const std::string& file) {
  int depth = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '"') {
      for (++i; i < text.size() && text[i] != '"'; ++i)
        if (text[i] == '\\') ++i;
    } else if (c == '/' && i + 1 < text.size() && text[i + 1] == '/') {
      i = text.find_first_of("\r\n", i);
      if (i == std::string_view::npos) return;
    } else if (c == '/' && i + 1 < text.size() && text[i + 1] == '*') {
      i = text.find("*/", i + 2);
      if (i == std::string_view::npos) return;
      ++i;
    } else if (c == '{') {
      if (++depth > max_text_nesting) too_deep("OpenGEX braces", i, file);
    } else if (c == '}' && depth > 0) {
      --depth;
    }
  }
}

}  // namespace mtk::assimp
