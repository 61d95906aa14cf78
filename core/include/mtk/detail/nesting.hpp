#pragma once
// Depth guards for text that third-party or recursive parsers will see: a file nesting
// 200,000 brackets overflows the stack of any recursive parser, so mtk measures the depth
// first, without recursion, and refuses what is deeper than any real file.

#include <string>
#include <string_view>

namespace mtk {

// Deeper than this, no real JSON or XML scene is; recursive parsers are safe well below it.
inline constexpr int max_text_nesting = 1000;

// Throws Error(bad_input) naming `file` when brackets ('[', '{') outside double-quoted
// strings (JSON's rules, backslash escapes included) nest deeper than `limit`.
void check_bracket_nesting(std::string_view text, const std::string& file, int limit = max_text_nesting);

// The same for XML elements: start tags not closed before the next one opens (a tag ends at
// the first ">" outside its quoted attribute values; comments, CDATA and instructions skipped).
void check_element_nesting(std::string_view text, const std::string& file, int limit = max_text_nesting);

}  // namespace mtk
