#pragma once
// Scanline files whose chunks mtk packs and deflates itself, in parallel, with libdeflate:
// OpenEXR 3.1 compresses ZIP chunk after chunk with zlib, which made EXR export 8x slower
// than the BVH import of the same clip (mtk bench export). The header bytes are still the
// library's (Imf::Header::writeTo); mtk adds the framing of a single-part scanline file
// (magic, version, offset table, then "y, size, data" per chunk) and the ZIP coding
// (bytes split into even and odd halves, each stored as the difference to the one before,
// then zlib), which OpenEXR's readers decode as their own.

#include <ImfCompression.h>
#include <ImfHeader.h>

#include <string>

namespace mtk::exr {

// The P and Q layers as the writer holds them: 4 floats per joint, a row per frame.
struct TextureLayers {
  const float* positions = nullptr;
  const float* rotations = nullptr;
  int joints = 0;
  int frames = 0;
  bool half = false;  // stored as 16-bit halves (the values already rounded to half)
};

// The compressions write_scanline_file handles: none, ZIPS and ZIP.
bool packs_own_chunks(Imf::Compression compression);

// The whole file for `header` (its channels the eight of exr_layout.hpp, its compression one
// packs_own_chunks accepts) and `layers`, on up to `threads` threads.
std::string write_scanline_file(const Imf::Header& header, const TextureLayers& layers, unsigned threads);

}  // namespace mtk::exr
