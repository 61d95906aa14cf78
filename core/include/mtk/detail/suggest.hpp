#pragma once
// "Did you mean ...?" for mistyped names of commands, options and plugins.

#include <string>
#include <vector>

namespace mtk {

// The known name closest to `wanted` by edit distance (insertions, deletions,
// substitutions and swaps of neighbours), if it is close enough to be a typo (at most a
// third of its length, at least 1, at most 3 edits); empty otherwise.
std::string closest_name(const std::string& wanted, const std::vector<std::string>& known);

}  // namespace mtk
