#pragma once
// Each format's structure measured before Assimp's recursive parsers see it, without
// recursion: how deep it nests (a stack overflow there takes the reading process down) and
// how much its declared sizes unpack to (Assimp allocates what a header claims). The reads
// run in a child process as well (isolated.hpp), so these checks are for a clear message
// naming the cause; they parse what they measure the way Assimp's tokenizers do: strings,
// comments, binary tokens.

#include <string>
#include <string_view>

namespace mtk::assimp {

// Binary FBX (node records, 32- or 64-bit offsets, arrays with their unpacked sizes) or
// ASCII FBX (braces outside strings and ';' comments).
void check_fbx(std::string_view bytes, const std::string& file, double budget_bytes, const std::string& how_to_raise);
// DirectX .x: text (Assimp's tokens: '//' and '#' comments at a token's start, no strings
// in its brace count), binary tokens, and the blocks of MSZIP-compressed files.
void check_x(std::string_view bytes, const std::string& file, double budget_bytes, const std::string& how_to_raise);
// Blitz3D .b3d: chunks within chunks (NODE in NODE is how its hierarchy nests).
void check_b3d(std::string_view bytes, const std::string& file);
// OpenGEX (OpenDDL): braces outside strings, '//' and '/* */' comments.
void check_opengex(std::string_view bytes, const std::string& file);

}  // namespace mtk::assimp
