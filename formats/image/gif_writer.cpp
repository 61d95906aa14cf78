#include "gif_writer.hpp"

#include <mtk/error.hpp>

#include <gif_lib.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace mtk::image {

namespace {

int to_stream(GifFileType* gif, const GifByteType* data, int length) {
  auto* out = static_cast<std::ostream*>(gif->UserData);
  out->write(reinterpret_cast<const char*>(data), length);
  return *out ? length : 0;
}

constexpr int cube = 6, greys = 40;

std::uint8_t palette_index(int r, int g, int b) {
  const int hi = std::max({r, g, b}), lo = std::min({r, g, b});
  if (hi - lo < 12) return static_cast<std::uint8_t>(cube * cube * cube + std::lround((r + g + b) / 3.0 * (greys - 1) / 255.0));
  auto level = [](int v) { return static_cast<int>(std::lround(v * (cube - 1) / 255.0)); };
  return static_cast<std::uint8_t>(level(r) * cube * cube + level(g) * cube + level(b));
}

void check(int status, int error) {
  if (status == GIF_ERROR) throw Error(ErrorCode::io, std::string("GIF encoder: ") + GifErrorString(error));
}

}  // namespace

void write_gif(std::ostream& out, int width, int height, const std::vector<std::vector<std::uint8_t>>& frames, int delay_cs,
               std::size_t stride) {
  int error = 0;
  GifFileType* gif = EGifOpen(&out, to_stream, &error);
  if (!gif) throw Error(ErrorCode::io, std::string("GIF encoder: ") + GifErrorString(error));
  struct Closer {
    GifFileType*& gif;
    ~Closer() {
      if (gif) EGifCloseFile(gif, nullptr);
    }
  } closer{gif};
  GifColorType colours[256] = {};
  for (int r = 0; r < cube; ++r)
    for (int g = 0; g < cube; ++g)
      for (int b = 0; b < cube; ++b)
        colours[r * cube * cube + g * cube + b] = {static_cast<GifByteType>(r * 51), static_cast<GifByteType>(g * 51),
                                                   static_cast<GifByteType>(b * 51)};
  for (int k = 0; k < greys; ++k) {
    const auto v = static_cast<GifByteType>(std::lround(k * 255.0 / (greys - 1)));
    colours[cube * cube * cube + k] = {v, v, v};
  }
  ColorMapObject* map = GifMakeMapObject(256, colours);
  EGifSetGifVersion(gif, true);  // GIF89a: needed for the delay and loop extensions; before the header
  const int screen = EGifPutScreenDesc(gif, width, height, 8, 0, map);
  GifFreeMapObject(map);
  check(screen, gif->Error);
  // NETSCAPE2.0: loop forever.
  check(EGifPutExtensionLeader(gif, APPLICATION_EXT_FUNC_CODE), gif->Error);
  check(EGifPutExtensionBlock(gif, 11, "NETSCAPE2.0"), gif->Error);
  const unsigned char loop[3] = {1, 0, 0};
  check(EGifPutExtensionBlock(gif, 3, loop), gif->Error);
  check(EGifPutExtensionTrailer(gif), gif->Error);
  std::vector<GifPixelType> row(static_cast<std::size_t>(width));
  for (const auto& frame : frames) {
    GraphicsControlBlock control{DISPOSAL_UNSPECIFIED, false, delay_cs, NO_TRANSPARENT_COLOR};
    GifByteType extension[4];
    EGifGCBToExtension(&control, extension);
    check(EGifPutExtension(gif, GRAPHICS_EXT_FUNC_CODE, 4, extension), gif->Error);
    check(EGifPutImageDesc(gif, 0, 0, width, height, false, nullptr), gif->Error);
    for (int y = 0; y < height; ++y) {
      const std::uint8_t* px = frame.data() + static_cast<std::size_t>(y) * stride;
      for (int x = 0; x < width; ++x) row[static_cast<std::size_t>(x)] = palette_index(px[4 * x + 2], px[4 * x + 1], px[4 * x]);
      check(EGifPutLine(gif, row.data(), width), gif->Error);
    }
  }
  GifFileType* done = gif;
  gif = nullptr;
  if (EGifCloseFile(done, &error) == GIF_ERROR) throw Error(ErrorCode::io, std::string("GIF encoder: ") + GifErrorString(error));
}

}  // namespace mtk::image
