#pragma once
// EXR animation textures: the clip's world positions and local rotations as two layers of
// one image, the skeleton in the header (layout in exr_layout.hpp and docs/formats.md).

#include <mtk/clip.hpp>
#include <mtk/io.hpp>

#include <ImfCompression.h>

#include <ostream>

namespace mtk::exr {

struct WriteSettings {
  bool half = false;  // 16-bit pixels instead of 32-bit floats
  Imf::Compression compression = Imf::ZIP_COMPRESSION;
  // Let OpenEXR pack and compress every chunk, also for none, ZIPS and ZIP, which mtk
  // otherwise does itself in parallel (exr_chunks.hpp); the option chunks=openexr.
  bool library_chunks = false;
};

void write(const Clip& clip, std::ostream& out, const WriteSettings& settings);
Clip read(const InputSource& source, Diagnostics& diagnostics);

// True when `head` starts with the OpenEXR magic number.
bool is_exr(std::string_view head);

}  // namespace mtk::exr
