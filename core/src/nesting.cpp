#include <mtk/detail/nesting.hpp>
#include <mtk/error.hpp>

namespace mtk {

namespace {
[[noreturn]] void too_deep(const char* what, std::size_t at, int limit, const std::string& file) {
  throw Error(ErrorCode::bad_input,
              std::string(what) + " nest deeper than " + std::to_string(limit) + " levels (at byte " + std::to_string(at) +
                  "): no real file does, and parsers would run out of stack",
              SourceLocation{file});
}
}  // namespace

void check_bracket_nesting(std::string_view text, const std::string& file, int limit) {
  int depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\')
        ++i;
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > limit) too_deep("brackets", i, limit, file);
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
}

void check_element_nesting(std::string_view text, const std::string& file, int limit) {
  int depth = 0;
  const std::size_t n = text.size();
  auto skip_past = [&](std::size_t from, std::string_view marker) {
    const std::size_t at = text.find(marker, from);
    return at == std::string_view::npos ? n : at + marker.size();
  };
  for (std::size_t i = text.find('<'); i != std::string_view::npos && i + 1 < n; i = text.find('<', i)) {
    const char next = text[i + 1];
    if (text.compare(i, 4, "<!--") == 0) {  // comments, CDATA and instructions may hold anything
      i = skip_past(i + 4, "-->");
    } else if (text.compare(i, 9, "<![CDATA[") == 0) {
      i = skip_past(i + 9, "]]>");
    } else if (next == '?') {
      i = skip_past(i + 2, "?>");
    } else if (next == '!') {
      i = skip_past(i + 2, ">");
    } else if (next == '/') {
      if (depth > 0) --depth;
      i = skip_past(i + 2, ">");
    } else {
      // A start tag ends at the first '>' outside its quoted attribute values (which may
      // hold '>' and "/>"); it opens an element unless it ends with "/>".
      std::size_t j = i + 1;
      while (j < n && text[j] != '>') {
        if (text[j] == '"' || text[j] == '\'') {
          const std::size_t close = text.find(text[j], j + 1);
          j = close == std::string_view::npos ? n : close + 1;
        } else {
          ++j;
        }
      }
      if (j >= n) return;
      if (text[j - 1] != '/' && ++depth > limit) too_deep("XML elements", i, limit, file);
      i = j + 1;
    }
    if (i >= n) return;
  }
}

}  // namespace mtk
