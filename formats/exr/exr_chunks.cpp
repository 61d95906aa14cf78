#include "exr_chunks.hpp"

#include "exr_layout.hpp"

#include <mtk/detail/parallel.hpp>
#include <mtk/error.hpp>

#include <ImfChannelList.h>
#include <ImfVersion.h>
#include <half.h>
#include <libdeflate.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

namespace mtk::exr {
namespace {

// libdeflate's level 1: about the size zlib's level 1 gave (the writer's setting before),
// several times faster. Float mocap bytes are mostly mantissa noise, so higher levels
// shrink the file by little.
constexpr int deflate_level = 1;

int lines_per_chunk(Imf::Compression compression) { return compression == Imf::ZIP_COMPRESSION ? 16 : 1; }

void put_u32(std::string& out, std::uint32_t v) {
  const char bytes[4] = {static_cast<char>(v), static_cast<char>(v >> 8), static_cast<char>(v >> 16), static_cast<char>(v >> 24)};
  out.append(bytes, 4);
}

// Where one channel's values live: every 4th float of a layer from `component` on.
struct ChannelSource {
  const float* layer;
  int component;
};

// In the header's channel order (alphabetical, as OpenEXR lays out each scanline).
std::vector<ChannelSource> channel_sources(const Imf::Header& header, const TextureLayers& layers) {
  std::vector<ChannelSource> sources;
  for (auto it = header.channels().begin(); it != header.channels().end(); ++it) {
    const std::string name = it.name();
    bool found = false;
    for (int k = 0; k < 4; ++k) {
      if (name == position_channels[static_cast<std::size_t>(k)]) sources.push_back({layers.positions, k}), found = true;
      if (name == rotation_channels[static_cast<std::size_t>(k)]) sources.push_back({layers.rotations, k}), found = true;
    }
    if (!found) throw Error(ErrorCode::internal, "EXR writer: unexpected channel " + name);
  }
  return sources;
}

// Scanlines [first, last) as OpenEXR stores them uncompressed: per scanline, per channel,
// every joint's value, little-endian.
void pack_lines(const TextureLayers& layers, const std::vector<ChannelSource>& sources, int first, int last, unsigned char* out) {
  const auto joints = static_cast<std::size_t>(layers.joints);
  for (int y = first; y < last; ++y) {
    for (const ChannelSource& channel : sources) {
      const float* values = channel.layer + 4 * static_cast<std::size_t>(y) * joints + static_cast<std::size_t>(channel.component);
      if (layers.half) {
        for (std::size_t x = 0; x < joints; ++x, out += 2) {
          const std::uint16_t bits = Imath::half(values[4 * x]).bits();
          std::memcpy(out, &bits, 2);
        }
      } else {
        for (std::size_t x = 0; x < joints; ++x, out += 4) std::memcpy(out, &values[4 * x], 4);
      }
    }
  }
}

// OpenEXR's ZIP predictor: the even bytes, then the odd ones, each byte then replaced by
// its difference to the byte before (offset by 128), so slowly varying floats deflate.
void predict(const unsigned char* in, std::size_t n, unsigned char* out) {
  unsigned char* even = out;
  unsigned char* odd = out + (n + 1) / 2;
  for (std::size_t i = 0; i < n; i += 2) {
    *even++ = in[i];
    if (i + 1 < n) *odd++ = in[i + 1];
  }
  int previous = out[0];
  for (std::size_t i = 1; i < n; ++i) {
    const int value = out[i];
    out[i] = static_cast<unsigned char>(value - previous + 128 + 256);
    previous = value;
  }
}

struct CompressorDeleter {
  void operator()(libdeflate_compressor* c) const { libdeflate_free_compressor(c); }
};

// OpenEXR sets this flag when a name is longer than 31 characters.
bool uses_long_names(const Imf::Header& header) {
  for (auto it = header.begin(); it != header.end(); ++it)
    if (std::strlen(it.name()) >= 32 || std::strlen(it.attribute().typeName()) >= 32) return true;
  for (auto it = header.channels().begin(); it != header.channels().end(); ++it)
    if (std::strlen(it.name()) >= 32) return true;
  return false;
}

}  // namespace

bool packs_own_chunks(Imf::Compression compression) {
  return compression == Imf::NO_COMPRESSION || compression == Imf::ZIPS_COMPRESSION || compression == Imf::ZIP_COMPRESSION;
}

std::string write_scanline_file(const Imf::Header& header, const TextureLayers& layers, unsigned threads) {
  const Imf::Compression compression = header.compression();
  if (!packs_own_chunks(compression)) throw Error(ErrorCode::internal, "EXR writer: no own chunk writer for this compression");
  header.sanityCheck(false);
  const std::vector<ChannelSource> sources = channel_sources(header, layers);
  const int lines = lines_per_chunk(compression);
  const int chunks = (layers.frames + lines - 1) / lines;
  const std::size_t line_bytes = sources.size() * static_cast<std::size_t>(layers.joints) * (layers.half ? 2 : 4);

  // Each part frames its run of chunks into its own text; chunk_sizes[c] is chunk c's framed size.
  const std::size_t parts = std::clamp<std::size_t>(threads, 1, static_cast<std::size_t>(chunks));
  std::vector<std::string> framed(parts);
  std::vector<std::size_t> chunk_sizes(static_cast<std::size_t>(chunks));
  run_parts(parts, [&](std::size_t part) {
    const auto [first_chunk, end_chunk] = part_range(static_cast<std::size_t>(chunks), part, parts);
    std::unique_ptr<libdeflate_compressor, CompressorDeleter> compressor;
    if (compression != Imf::NO_COMPRESSION) {
      compressor.reset(libdeflate_alloc_compressor(deflate_level));
      if (!compressor) throw Error(ErrorCode::io, "EXR writer: out of memory for the compressor");
    }
    const std::size_t chunk_bytes = line_bytes * static_cast<std::size_t>(lines);
    std::vector<unsigned char> packed(chunk_bytes), predicted(compressor ? chunk_bytes : 0),
        deflated(compressor ? libdeflate_zlib_compress_bound(compressor.get(), chunk_bytes) : 0);
    std::string text;  // on this thread's stack, not beside the other parts' (false sharing)
    for (int c = first_chunk; c < end_chunk; ++c) {
      const int y = c * lines, last = std::min(layers.frames, y + lines);
      const std::size_t raw_size = line_bytes * static_cast<std::size_t>(last - y);
      pack_lines(layers, sources, y, last, packed.data());
      const unsigned char* data = packed.data();
      std::size_t size = raw_size;
      if (compressor) {
        predict(packed.data(), raw_size, predicted.data());
        const std::size_t deflated_size =
            libdeflate_zlib_compress(compressor.get(), predicted.data(), raw_size, deflated.data(), deflated.size());
        // A chunk that does not shrink is stored as it is; readers tell by its size.
        if (deflated_size > 0 && deflated_size < raw_size) data = deflated.data(), size = deflated_size;
      }
      const std::size_t before = text.size();
      put_u32(text, static_cast<std::uint32_t>(y));  // data window starts at 0
      put_u32(text, static_cast<std::uint32_t>(size));
      text.append(reinterpret_cast<const char*>(data), size);
      chunk_sizes[static_cast<std::size_t>(c)] = text.size() - before;
    }
    framed[part] = std::move(text);
  });

  MemoryOStream head(65536);
  std::string start;
  put_u32(start, static_cast<std::uint32_t>(Imf::MAGIC));
  put_u32(start, static_cast<std::uint32_t>(Imf::EXR_VERSION | (uses_long_names(header) ? Imf::LONG_NAMES_FLAG : 0)));
  head.write(start.data(), static_cast<int>(start.size()));
  header.writeTo(head);
  std::string out = head.bytes();
  // The offset table: where each chunk starts, from the file's first byte.
  std::uint64_t offset = out.size() + 8 * static_cast<std::uint64_t>(chunks);
  std::size_t total = static_cast<std::size_t>(offset);
  for (const std::string& t : framed) total += t.size();
  out.reserve(total);
  for (std::size_t size : chunk_sizes) {
    put_u32(out, static_cast<std::uint32_t>(offset));
    put_u32(out, static_cast<std::uint32_t>(offset >> 32));
    offset += size;
  }
  for (const std::string& t : framed) out += t;
  return out;
}

}  // namespace mtk::exr
