#pragma once
// The viewer page around the clips: viewer/page.html with the bundled script, split where
// the clips go (generated at build time by embed_page.cmake).

#include <string>

namespace mtk::html {

std::string page_head();  // up to the clips; holds the @MTK_TITLE@ marker
std::string page_tail();  // after the clips: the script

}  // namespace mtk::html
