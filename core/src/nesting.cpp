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
  for (std::size_t i = text.find('<'); i != std::string_view::npos && i + 1 < text.size(); i = text.find('<', i + 1)) {
    const char next = text[i + 1];
    if (text.compare(i, 4, "<!--") == 0) {  // comments and CDATA may hold anything
      i = text.find("-->", i + 4);
      if (i == std::string_view::npos) return;
      continue;
    }
    if (text.compare(i, 9, "<![CDATA[") == 0) {
      i = text.find("]]>", i + 9);
      if (i == std::string_view::npos) return;
      continue;
    }
    if (next == '?' || next == '!') continue;
    if (next == '/') {
      if (depth > 0) --depth;
      continue;
    }
    const std::size_t close = text.find('>', i + 1);
    if (close == std::string_view::npos) return;
    if (text[close - 1] != '/' && ++depth > limit) too_deep("XML elements", i, limit, file);
  }
}

}  // namespace mtk
