#pragma once
// The animation-texture layout shared by the EXR writer and reader (docs/formats.md, "EXR layout").
//   pixel (x = joint, y = frame); y = 0 is the first frame (top row)
//   P.R P.G P.B P.A: world position x y z of the joint, 1
//   Q.R Q.G Q.B Q.A: local rotation quaternion x y z w
// Header attributes (all prefixed "mtk"): the skeleton, units and up axis, so the file
// reads back to a full clip.

#include <mtk/clip.hpp>

#include <ImfFrameBuffer.h>
#include <ImfIO.h>

#include <array>
#include <string>
#include <string_view>

namespace mtk::exr {

inline constexpr int layout_version = 1;
inline constexpr std::array<const char*, 4> position_channels{"P.R", "P.G", "P.B", "P.A"};
inline constexpr std::array<const char*, 4> rotation_channels{"Q.R", "Q.G", "Q.B", "Q.A"};

namespace attribute {
inline constexpr const char* layout_version = "mtkLayoutVersion";     // int
inline constexpr const char* frame_rate = "mtkFrameRate";             // double, frames per second
inline constexpr const char* clip_name = "mtkClipName";               // string
inline constexpr const char* joint_names = "mtkJointNames";           // stringvector
inline constexpr const char* parents = "mtkParents";                  // string: a parent index per joint, -1 for roots
inline constexpr const char* rest_offsets = "mtkRestOffsets";         // floatvector: x y z per joint
inline constexpr const char* channels = "mtkJointChannels";           // stringvector: "tx ty tz rz rx ry" per joint
inline constexpr const char* composition = "mtkRotationComposition";  // stringvector: first_outermost|first_innermost
inline constexpr const char* channel_frames = "mtkChannelFrames";     // floatvector: x y z w per joint
inline constexpr const char* end_sites = "mtkEndSites";               // floatvector: has x y z per joint
inline constexpr const char* length_unit = "mtkLengthUnit";           // string, e.g. "cm"
inline constexpr const char* metres_per_unit = "mtkMetresPerUnit";    // double
inline constexpr const char* up_axis = "mtkUpAxis";                   // string "y" or "z"
inline constexpr const char* position_min = "mtkPositionMin";         // v3f, over all frames and joints
inline constexpr const char* position_max = "mtkPositionMax";         // v3f
}  // namespace attribute

// The eight slices of the P and Q layers over interleaved pixels (x y z w / x y z 1 per
// joint, a row per frame) of `type`, whose first pixel is (first_x, first_row): OpenEXR
// addresses slices by absolute pixel coordinates.
Imf::FrameBuffer texture_slices(Imf::PixelType type, char* positions, char* rotations, std::size_t joints, int first_x = 0,
                                int first_row = 0);

// "tx ty tz rz rx ry" and back; parse returns false on an unknown name.
std::string channel_list(const Joint& joint);
bool parse_channel_list(std::string_view text, std::vector<Channel>& channels);

// OpenEXR reads and writes through these: the writer's bytes go to the sink only when the
// whole file is complete, and the reader parses the bytes mtk already mapped.
class MemoryOStream final : public Imf::OStream {
 public:
  explicit MemoryOStream(std::size_t expected_bytes) : Imf::OStream("memory") { bytes_.reserve(expected_bytes); }
  void write(const char c[], int n) override;
  uint64_t tellp() override { return position_; }
  void seekp(uint64_t pos) override { position_ = pos; }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
  uint64_t position_ = 0;
};

class MemoryIStream final : public Imf::IStream {
 public:
  MemoryIStream(std::string_view bytes, const std::string& name) : Imf::IStream(name.c_str()), bytes_(bytes) {}
  bool read(char c[], int n) override;
  uint64_t tellg() override { return position_; }
  void seekg(uint64_t pos) override { position_ = pos; }

 private:
  std::string_view bytes_;
  uint64_t position_ = 0;
};

}  // namespace mtk::exr
