#pragma once
// Animated GIF from RGB frames (giflib): a fixed 256-colour palette (6x6x6 cube and 40
// greys), so the same frames always give the same file; loops forever.

#include <cstdint>
#include <ostream>
#include <vector>

namespace mtk::image {

// `frames`: each width*height*4 bytes, Cairo's ARGB32 (B, G, R, A in memory on
// little-endian). `delay_cs`: per-frame delay in hundredths of a second.
void write_gif(std::ostream& out, int width, int height, const std::vector<std::vector<std::uint8_t>>& frames, int delay_cs,
               std::size_t stride);

}  // namespace mtk::image
