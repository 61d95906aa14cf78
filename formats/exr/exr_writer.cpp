#include "exr.hpp"
#include "exr_chunks.hpp"
#include "exr_layout.hpp"

#include <mtk/detail/parallel.hpp>
#include <mtk/error.hpp>
#include <mtk/fk.hpp>
#include <mtk/threads.hpp>

#include <ImfChannelList.h>
#include <ImfDoubleAttribute.h>
#include <ImfFloatVectorAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStandardAttributes.h>
#include <ImfStringAttribute.h>
#include <ImfStringVectorAttribute.h>
#include <ImfVecAttribute.h>
#include <half.h>

#include <algorithm>
#include <cmath>

namespace mtk::exr {
namespace {

// The closest rational with a small denominator, for the standard framesPerSecond
// attribute (mtkFrameRate keeps the exact value).
Imf::Rational rational_rate(double fps) {
  for (unsigned d : {1u, 1001u, 1000u, 100000u}) {
    const double n = std::round(fps * d);
    if (std::abs(n / d - fps) < 1e-9 * fps && n < 2147483647.0) return Imf::Rational(static_cast<int>(n), d);
  }
  return Imf::Rational(fps);
}

// Half keeps 11 significant bits, so a rotation read back is off by up to ~5e-4 rad, and
// down a chain of local rotations those errors add up. Each joint's stored rotation is
// instead taken relative to its parent as a reader will rebuild it (rounded, normalized),
// so every joint's world rotation is within one rounding of the truth, at any depth.
void compensate_half_rounding(const Skeleton& skeleton, const Motion& motion, int begin, int end, std::vector<float>& rotations) {
  const auto joints = static_cast<std::size_t>(skeleton.size());
  std::vector<Quat> truth(joints), rebuilt(joints);
  for (int f = begin; f < end; ++f) {
    for (std::size_t j = 0; j < joints; ++j) {
      const int parent = skeleton[static_cast<int>(j)].parent;
      const Quat local = motion.rotation(f, static_cast<int>(j)).normalized();
      truth[j] = parent < 0 ? local : Quat(truth[static_cast<std::size_t>(parent)] * local);
      Quat wanted = parent < 0 ? local : Quat(rebuilt[static_cast<std::size_t>(parent)].conjugate() * truth[j]);
      if (wanted.dot(local) < 0) wanted.coeffs() = -wanted.coeffs();  // keep the source's sign
      float* out = &rotations[4 * (static_cast<std::size_t>(f) * joints + j)];
      const double values[4] = {wanted.x(), wanted.y(), wanted.z(), wanted.w()};
      for (int k = 0; k < 4; ++k) out[k] = static_cast<float>(Imath::half(static_cast<float>(values[k])));
      const Quat stored = Quat(out[3], out[0], out[1], out[2]).normalized();
      rebuilt[j] = parent < 0 ? stored : Quat(rebuilt[static_cast<std::size_t>(parent)] * stored);
    }
  }
}

}  // namespace

void write(const Clip& clip, std::ostream& out, const WriteSettings& settings) {
  const Skeleton& skeleton = clip.skeleton;
  const Motion& motion = clip.motion;
  const int joints = skeleton.size();
  const int frames = motion.frame_count();
  if (frames == 0) throw Error(ErrorCode::bad_input, "the clip has no frames to store");

  // Pixels: 4 floats per joint per frame for each layer, frame-major like the image rows.
  const std::size_t pixels = static_cast<std::size_t>(joints) * static_cast<std::size_t>(frames);
  std::vector<float> positions(4 * pixels), rotations(4 * pixels);
  // Frames in parallel runs (FK and the pixels were a fifth of the ZIP export's time).
  const unsigned threads = thread_budget();
  const std::size_t parts = std::clamp<std::size_t>(threads, 1, static_cast<std::size_t>(frames) / 256 + 1);
  std::vector<Bounds> part_bounds(parts);
  run_parts(parts, [&](std::size_t part) {
    const auto [begin, end] = part_range(static_cast<std::size_t>(frames), part, parts);
    const std::vector<Vec3> world = world_positions(skeleton, motion, begin, end);
    Bounds bounds;
    const std::size_t first = static_cast<std::size_t>(begin) * static_cast<std::size_t>(joints);
    for (std::size_t i = first; i < static_cast<std::size_t>(end) * static_cast<std::size_t>(joints); ++i) {
      const Vec3& p = world[i - first];
      bounds.add(p);
      for (int k = 0; k < 3; ++k) positions[4 * i + static_cast<std::size_t>(k)] = static_cast<float>(p[k]);
      positions[4 * i + 3] = 1.0f;
      const Quat q = motion.rotations()[i].normalized();
      rotations[4 * i + 0] = static_cast<float>(q.x());
      rotations[4 * i + 1] = static_cast<float>(q.y());
      rotations[4 * i + 2] = static_cast<float>(q.z());
      rotations[4 * i + 3] = static_cast<float>(q.w());
    }
    if (settings.half) compensate_half_rounding(skeleton, motion, begin, end, rotations);
    part_bounds[part] = bounds;
  });
  Bounds bounds;
  for (const Bounds& b : part_bounds)
    if (!b.empty()) bounds.add(b.min), bounds.add(b.max);

  Imf::Header header(joints, frames);
  header.compression() = settings.compression;
  // zlib level 1 where OpenEXR compresses (library_chunks): on float mocap the files are as
  // small as at the default 4 (the bytes are mostly mantissa noise).
  header.zipCompressionLevel() = 1;
  const Imf::PixelType type = settings.half ? Imf::HALF : Imf::FLOAT;
  for (const char* name : position_channels) header.channels().insert(name, Imf::Channel(type));
  for (const char* name : rotation_channels) header.channels().insert(name, Imf::Channel(type));

  std::vector<std::string> names, channels, composition;
  std::vector<float> offsets, frames_of_channels, end_sites;
  std::string parents;
  for (int j = 0; j < joints; ++j) {
    const Joint& joint = skeleton[j];
    names.push_back(joint.name);
    channels.push_back(channel_list(joint));
    composition.push_back(joint.composition == RotationComposition::first_innermost ? "first_innermost" : "first_outermost");
    if (j) parents += ' ';
    parents += std::to_string(joint.parent);
    for (int k = 0; k < 3; ++k) offsets.push_back(static_cast<float>(joint.offset[k]));
    const Quat& c = joint.channel_frame;
    for (double v : {c.x(), c.y(), c.z(), c.w()}) frames_of_channels.push_back(static_cast<float>(v));
    end_sites.push_back(joint.end_site ? 1.0f : 0.0f);
    for (int k = 0; k < 3; ++k) end_sites.push_back(joint.end_site ? static_cast<float>((*joint.end_site)[k]) : 0.0f);
  }
  const Metadata& meta = clip.metadata;
  header.insert(attribute::layout_version, Imf::IntAttribute(layout_version));
  header.insert(attribute::frame_rate, Imf::DoubleAttribute(motion.frame_rate));
  Imf::addFramesPerSecond(header, rational_rate(motion.frame_rate));
  header.insert(attribute::clip_name, Imf::StringAttribute(meta.name));
  header.insert(attribute::joint_names, Imf::StringVectorAttribute(names));
  header.insert(attribute::parents, Imf::StringAttribute(parents));
  header.insert(attribute::rest_offsets, Imf::FloatVectorAttribute(offsets));
  header.insert(attribute::channels, Imf::StringVectorAttribute(channels));
  header.insert(attribute::composition, Imf::StringVectorAttribute(composition));
  header.insert(attribute::channel_frames, Imf::FloatVectorAttribute(frames_of_channels));
  header.insert(attribute::end_sites, Imf::FloatVectorAttribute(end_sites));
  header.insert(attribute::length_unit, Imf::StringAttribute(meta.unit_name));
  header.insert(attribute::metres_per_unit, Imf::DoubleAttribute(meta.metres_per_unit));
  header.insert(attribute::up_axis, Imf::StringAttribute(to_string(meta.up)));
  auto v3f = [](const Vec3& v) { return Imath::V3f(static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())); };
  header.insert(attribute::position_min, Imf::V3fAttribute(v3f(bounds.min)));
  header.insert(attribute::position_max, Imf::V3fAttribute(v3f(bounds.max)));

  if (packs_own_chunks(settings.compression) && !settings.library_chunks) {
    const TextureLayers layers{positions.data(), rotations.data(), joints, frames, settings.half};
    const std::string bytes = write_scanline_file(header, layers, threads);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    return;
  }
  // The whole file is built in memory: OpenEXR seeks back to write its offset table.
  MemoryOStream stream(2 * positions.size() * sizeof(float) + 65536);
  {
    // No OpenEXR thread pool: it is process-wide state, and it made per-scanline blocks
    // (none, RLE) 15x slower for 1.5x on ZIP (measured with mtk bench export).
    Imf::OutputFile file(stream, header);
    // OpenEXR writes a channel only from a slice of its own pixel type.
    std::vector<Imath::half> half_positions, half_rotations;
    if (settings.half) {
      half_positions.assign(positions.begin(), positions.end());
      half_rotations.assign(rotations.begin(), rotations.end());
    }
    char* p = settings.half ? reinterpret_cast<char*>(half_positions.data()) : reinterpret_cast<char*>(positions.data());
    char* q = settings.half ? reinterpret_cast<char*>(half_rotations.data()) : reinterpret_cast<char*>(rotations.data());
    const Imf::FrameBuffer buffer = texture_slices(type, p, q, static_cast<std::size_t>(joints));
    file.setFrameBuffer(buffer);
    file.writePixels(frames);
  }
  out.write(stream.bytes().data(), static_cast<std::streamsize>(stream.bytes().size()));
}

}  // namespace mtk::exr
