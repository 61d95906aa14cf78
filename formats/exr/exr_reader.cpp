#include "exr.hpp"
#include "exr_layout.hpp"

#include <mtk/error.hpp>

#include <ImfChannelList.h>
#include <ImfDoubleAttribute.h>
#include <ImfFloatVectorAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfStringAttribute.h>
#include <ImfStringVectorAttribute.h>
#include <ImfVersion.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <utility>

namespace mtk::exr {
namespace {

class HeaderReader {
 public:
  HeaderReader(const Imf::Header& header, const std::string& file) : header_(header), file_(file) {}

  template <class Attribute>
  const auto& get(const char* name) const {
    const Attribute* a = header_.findTypedAttribute<Attribute>(name);
    if (!a) fail(std::string("missing header attribute ") + name + " (of type " + Attribute::staticTypeName() + ")");
    return a->value();
  }
  template <class Attribute>
  const auto& sized(const char* name, std::size_t count) const {
    const auto& v = get<Attribute>(name);
    if (v.size() != count)
      fail(std::string("header attribute ") + name + " has " + std::to_string(v.size()) + " values, expected " + std::to_string(count));
    return v;
  }
  [[noreturn]] void fail(const std::string& message) const {
    throw Error(ErrorCode::bad_input,
                message + " (an mtk animation texture, layout version " + std::to_string(layout_version) + ", was expected)",
                SourceLocation{file_});
  }

 private:
  const Imf::Header& header_;
  const std::string& file_;
};

std::vector<int> parse_parents(const std::string& text, const HeaderReader& header) {
  std::vector<int> out;
  const char* p = text.data();
  const char* end = p + text.size();
  while (p < end) {
    if (*p == ' ') {
      ++p;
      continue;
    }
    int v = 0;
    auto [next, ec] = std::from_chars(p, end, v);
    if (ec != std::errc())
      header.fail(std::string("header attribute ") + attribute::parents + " holds '" +
                  text.substr(static_cast<std::size_t>(p - text.data()), 12) + "', not joint indices");
    out.push_back(v);
    p = next;
  }
  return out;
}

// Bytes a value of a fixed-size OpenEXR type takes; 0 for types whose size varies.
std::size_t fixed_value_size(std::string_view type) {
  static const std::pair<std::string_view, std::size_t> sizes[] = {{"box2i", 16},      {"box2f", 16},   {"chromaticities", 32},
                                                                   {"compression", 1}, {"double", 8},   {"envmap", 1},
                                                                   {"float", 4},       {"int", 4},      {"keycode", 28},
                                                                   {"lineOrder", 1},   {"m33f", 36},    {"m33d", 72},
                                                                   {"m44f", 64},       {"m44d", 128},   {"rational", 8},
                                                                   {"timecode", 8},    {"v2i", 8},      {"v2f", 8},
                                                                   {"v2d", 16},        {"v3i", 12},     {"v3f", 12},
                                                                   {"v3d", 24},        {"tiledesc", 9}, {"deepImageState", 1}};
  for (const auto& [name, size] : sizes)
    if (name == type) return size;
  return 0;
}

// Walks the header's attribute list (name, type, size, value) and checks every size fits
// in the file and agrees with what the value's type reads: OpenEXR allocates what an
// attribute claims before it reads it, and reads a channel list, a preview image or a
// fixed-size value by its type rather than by its size, so a size that disagrees would
// put OpenEXR at other bytes than this walk, reading sizes this walk never checked.
void check_attribute_sizes(std::string_view bytes, const std::string& file) {
  std::size_t at = 8;
  auto fail = [&](const std::string& why) {
    throw Error(ErrorCode::bad_input, "corrupt or truncated EXR header: " + why, SourceLocation{file});
  };
  auto text = [&](std::size_t from, std::size_t end_limit, const char* what) {
    const std::size_t end = bytes.substr(0, end_limit).find('\0', from);
    if (end == std::string_view::npos || end - from > 255) fail(std::string("no end to ") + what + " at byte " + std::to_string(from));
    return bytes.substr(from, end - from);
  };
  auto read_u32 = [&](std::size_t from) {
    std::uint32_t v = 0;
    std::memcpy(&v, bytes.data() + from, 4);
    return v;
  };
  for (;;) {
    const std::string_view name = text(at, bytes.size(), "an attribute name");
    at += name.size() + 1;
    if (name.empty()) return;
    const std::string_view type = text(at, bytes.size(), "an attribute type");
    at += type.size() + 1;
    const std::string quoted = "attribute '" + std::string(name) + "'";
    if (bytes.size() - at < 4) fail(quoted + " has no size");
    const auto size = static_cast<std::int32_t>(read_u32(at));
    at += 4;
    if (size < 0 || static_cast<std::size_t>(size) > bytes.size() - at)
      fail(quoted + " claims " + std::to_string(size) + " bytes, " + std::to_string(bytes.size() - at) + " are left");
    const std::size_t end = at + static_cast<std::size_t>(size);
    const std::size_t fixed = fixed_value_size(type);
    if (fixed != 0 && static_cast<std::size_t>(size) != fixed)
      fail(quoted + " of type " + std::string(type) + " has " + std::to_string(size) + " bytes, not " + std::to_string(fixed));
    if (type == "chlist") {
      // Entries of a name and 16 bytes, up to an empty name that must be the last byte.
      std::size_t c = at;
      for (;;) {
        if (c >= end) fail(quoted + " has no end to its channel list within its " + std::to_string(size) + " bytes");
        const std::string_view channel = text(c, end, "a channel name");
        c += channel.size() + 1;
        if (channel.empty()) break;
        c += 16;
      }
      if (c != end) fail(quoted + " lists channels over " + std::to_string(c - at) + " bytes, but its size is " + std::to_string(size));
    } else if (type == "stringvector") {
      // Strings of a 4-byte length and that many bytes, filling the size exactly.
      std::size_t c = at;
      while (c < end) {
        const auto length = static_cast<std::int32_t>(end - c >= 4 ? read_u32(c) : 0xffffffffu);
        if (length < 0 || static_cast<std::size_t>(length) > end - c - 4)
          fail(quoted + " holds a string that runs past its " + std::to_string(size) + " bytes");
        c += 4 + static_cast<std::size_t>(length);
      }
    } else if (type == "floatvector" && size % 4 != 0) {
      fail(quoted + " is a float vector of " + std::to_string(size) + " bytes, not a multiple of 4");
    } else if (type == "preview") {
      if (size < 8 || 8 + 4 * static_cast<std::uint64_t>(read_u32(at)) * read_u32(at + 4) != static_cast<std::uint64_t>(size))
        fail(quoted + " is a preview image whose width and height do not match its " + std::to_string(size) + " bytes");
    }
    at = end;
  }
}

}  // namespace

bool is_exr(std::string_view head) { return head.size() >= 4 && Imf::isImfMagic(head.data()); }

Clip read(const InputSource& source, Diagnostics& diagnostics) {
  (void)diagnostics;
  const std::string& file = source.name();
  const std::string_view bytes = source.bytes();
  if (!is_exr(bytes)) throw Error(ErrorCode::bad_input, "not an OpenEXR file (no EXR magic number)", SourceLocation{file});
  try {
    // The header is read and checked on its own first: opening the file allocates for the
    // image the header claims, before mtk could check the claim against the file.
    if (bytes.size() < 8)
      throw Error(ErrorCode::bad_input, "corrupt or truncated EXR: the file ends inside its version field", SourceLocation{file});
    std::uint32_t file_version = 0;
    std::memcpy(&file_version, bytes.data() + 4, sizeof file_version);  // little-endian, as EXR is
    if (file_version & (Imf::TILED_FLAG | Imf::NON_IMAGE_FLAG | Imf::MULTI_PART_FILE_FLAG))
      throw Error(ErrorCode::bad_input, "a tiled, deep or multi-part EXR; an mtk animation texture is one scanline image",
                  SourceLocation{file});
    check_attribute_sizes(bytes, file);
    Imf::Header header;
    MemoryIStream header_stream(bytes, file);
    header_stream.seekg(8);
    int version_field = static_cast<int>(file_version);
    header.readFrom(header_stream, version_field);
    HeaderReader attributes(header, file);
    const int version = attributes.get<Imf::IntAttribute>(attribute::layout_version);
    if (version != layout_version)
      throw Error(
          ErrorCode::unsupported,
          "animation texture layout version " + std::to_string(version) + "; this mtk reads version " + std::to_string(layout_version),
          SourceLocation{file});

    const Imath::Box2i window = header.dataWindow();
    const long long width = static_cast<long long>(window.max.x) - window.min.x + 1;
    const long long height = static_cast<long long>(window.max.y) - window.min.y + 1;
    const auto& names = attributes.get<Imf::StringVectorAttribute>(attribute::joint_names);
    if (width < 1 || height < 1 || static_cast<std::size_t>(width) != names.size())
      attributes.fail("image is " + std::to_string(width) + " x " + std::to_string(height) + " pixels for " + std::to_string(names.size()) +
                      " joints; the width must be the joint count and the height at least one frame");
    // Pixels decoded from this many bytes cannot exceed zlib's best ratio (about 1032:1):
    // a header claiming more is corrupt, and must not make mtk allocate for it.
    const double pixel_bytes = 8.0 * 4.0;
    if (static_cast<double>(width) * static_cast<double>(height) * pixel_bytes > 1100.0 * static_cast<double>(bytes.size()) + 1e6)
      attributes.fail(std::to_string(width) + " x " + std::to_string(height) + " pixels cannot be stored in a file of " +
                      std::to_string(bytes.size()) + " bytes");
    for (const auto* layer : {&position_channels, &rotation_channels})
      for (const char* name : *layer)
        if (!header.channels().findChannel(name)) attributes.fail(std::string("missing channel ") + name);

    MemoryIStream stream(bytes, file);
    Imf::InputFile input(stream);
    const auto joints = static_cast<std::size_t>(width);
    const int frames = static_cast<int>(height);
    const auto parents = parse_parents(attributes.get<Imf::StringAttribute>(attribute::parents), attributes);
    if (parents.size() != joints)
      attributes.fail(std::string("header attribute ") + attribute::parents + " has " + std::to_string(parents.size()) +
                      " values, expected " + std::to_string(joints));
    const auto& offsets = attributes.sized<Imf::FloatVectorAttribute>(attribute::rest_offsets, 3 * joints);
    const auto& channels = attributes.sized<Imf::StringVectorAttribute>(attribute::channels, joints);
    const auto& composition = attributes.sized<Imf::StringVectorAttribute>(attribute::composition, joints);
    const auto& channel_frames = attributes.sized<Imf::FloatVectorAttribute>(attribute::channel_frames, 4 * joints);
    const auto& end_sites = attributes.sized<Imf::FloatVectorAttribute>(attribute::end_sites, 4 * joints);
    const double fps = attributes.get<Imf::DoubleAttribute>(attribute::frame_rate);

    Clip clip;
    Skeleton& skeleton = clip.skeleton;
    std::vector<int> translated;
    for (std::size_t j = 0; j < joints; ++j) {
      Joint joint;
      joint.name = names[j];
      joint.parent = parents[j];
      if (joint.parent < -1 || joint.parent >= static_cast<int>(j))
        attributes.fail("joint " + std::to_string(j) + " ('" + joint.name + "') has parent " + std::to_string(joint.parent) +
                        "; parents come before their children");
      joint.offset = Vec3(offsets[3 * j], offsets[3 * j + 1], offsets[3 * j + 2]);
      if (!parse_channel_list(channels[j], joint.channels))
        attributes.fail("joint '" + joint.name + "' has unknown channels '" + channels[j] + "'");
      if (composition[j] == "first_innermost") {
        joint.composition = RotationComposition::first_innermost;
      } else if (composition[j] != "first_outermost") {
        attributes.fail("joint '" + joint.name + "' has rotation composition '" + composition[j] + "'");
      }
      joint.channel_frame = Quat(channel_frames[4 * j + 3], channel_frames[4 * j], channel_frames[4 * j + 1], channel_frames[4 * j + 2]);
      if (!(std::abs(joint.channel_frame.norm() - 1.0) < 1e-3))
        attributes.fail("joint '" + joint.name + "' has a channel frame that is no rotation");
      joint.channel_frame.normalize();
      if (end_sites[4 * j] != 0.0f) joint.end_site = Vec3(end_sites[4 * j + 1], end_sites[4 * j + 2], end_sites[4 * j + 3]);
      bool moves = false;
      for (Channel c : joint.channels) moves = moves || is_translation(c);
      if (moves) translated.push_back(static_cast<int>(j));
      skeleton.joints.push_back(std::move(joint));
    }

    // Rows are decoded a block of frames at a time and memory grows with what decoded: a
    // header that claims more frames than the file holds fails at the first missing block
    // without mtk allocating for the claim.
    constexpr int rows_per_read = 256;
    std::vector<float> positions(4 * joints * rows_per_read), rotations(positions.size());
    std::vector<Quat> all_rotations;
    std::vector<Vec3> all_translations;
    std::vector<Quat> world(joints);
    for (int first_row = window.min.y; first_row <= window.max.y;) {
      const int last_row = static_cast<int>(std::min<long long>(static_cast<long long>(first_row) + rows_per_read - 1, window.max.y));
      const Imf::FrameBuffer buffer = texture_slices(Imf::FLOAT, reinterpret_cast<char*>(positions.data()),
                                                     reinterpret_cast<char*>(rotations.data()), joints, window.min.x, first_row);
      input.setFrameBuffer(buffer);
      input.readPixels(first_row, last_row);
      for (int row = 0; row <= last_row - first_row; ++row) {
        const int f = first_row - window.min.y + row;
        for (std::size_t j = 0; j < joints; ++j) {
          const std::size_t i = static_cast<std::size_t>(row) * joints + j;
          Quat q(rotations[4 * i + 3], rotations[4 * i], rotations[4 * i + 1], rotations[4 * i + 2]);
          const double norm = q.norm();
          if (!(norm > 0.5 && norm < 1.5))
            throw Error(ErrorCode::bad_input,
                        "pixel (" + std::to_string(j) + ", " + std::to_string(f) +
                            ") of layer Q is no rotation (|q| = " + std::to_string(norm) + ")",
                        SourceLocation{file});
          q.normalize();
          all_rotations.push_back(q);
          const int parent = skeleton[static_cast<int>(j)].parent;
          world[j] = parent < 0 ? q : Quat(world[static_cast<std::size_t>(parent)] * q);
        }
        // Animated translations from the world positions: local = R_parent^-1 (P - P_parent).
        for (int joint : translated) {
          const auto j = static_cast<std::size_t>(joint);
          const std::size_t i = static_cast<std::size_t>(row) * joints + j;
          Vec3 p(positions[4 * i], positions[4 * i + 1], positions[4 * i + 2]);
          const int parent = skeleton[joint].parent;
          if (parent >= 0) {
            const std::size_t ip = static_cast<std::size_t>(row) * joints + static_cast<std::size_t>(parent);
            const Vec3 pp(positions[4 * ip], positions[4 * ip + 1], positions[4 * ip + 2]);
            p = world[static_cast<std::size_t>(parent)].conjugate() * (p - pp);
          }
          all_translations.push_back(p);
        }
      }
      first_row = last_row + 1;
    }
    Motion& motion = clip.motion;
    motion = Motion(frames, static_cast<int>(joints), fps, translated);
    motion.rotations() = std::move(all_rotations);
    motion.translations() = std::move(all_translations);

    Metadata& meta = clip.metadata;
    meta.name = attributes.get<Imf::StringAttribute>(attribute::clip_name);
    meta.unit_name = attributes.get<Imf::StringAttribute>(attribute::length_unit);
    meta.metres_per_unit = attributes.get<Imf::DoubleAttribute>(attribute::metres_per_unit);
    if (!(meta.metres_per_unit > 0)) attributes.fail("the length unit is not positive");
    const std::string up = attributes.get<Imf::StringAttribute>(attribute::up_axis);
    if (up == "Y" || up == "y") {
      meta.up = UpAxis::y;
    } else if (up == "Z" || up == "z") {
      meta.up = UpAxis::z;
    } else {
      attributes.fail("up axis '" + up + "' is neither Y nor Z");
    }
    return clip;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    // OpenEXR's own messages (Iex) for truncated or corrupt data.
    throw Error(ErrorCode::bad_input, std::string("corrupt or truncated EXR: ") + e.what(), SourceLocation{file});
  }
}

}  // namespace mtk::exr
