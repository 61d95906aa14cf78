// The npz exporter read back by a ZIP and .npy reader written here (not numpy: the Python
// tests do that), so the archive's structure is checked wherever the suite runs.
#include <mtk/fk.hpp>

#include "test_support.hpp"

#include <zlib.h>

#include <cstring>
#include <map>

namespace mtk {
namespace {

std::uint32_t u32(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  std::memcpy(&v, s.data() + at, 4);
  return v;
}
std::uint16_t u16(const std::string& s, std::size_t at) {
  std::uint16_t v = 0;
  std::memcpy(&v, s.data() + at, 2);
  return v;
}

struct Member {
  std::string header;  // the .npy dict
  std::string data;    // the array bytes
};

// Walks the central directory; checks each member's CRC, sizes and local header.
std::map<std::string, Member> read_npz(const std::string& zip) {
  const std::size_t end = zip.size() - 22;
  EXPECT_EQ(u32(zip, end), 0x06054b50u);
  const std::size_t count = u16(zip, end + 10);
  std::size_t at = u32(zip, end + 16);
  std::map<std::string, Member> out;
  for (std::size_t k = 0; k < count; ++k) {
    EXPECT_EQ(u32(zip, at), 0x02014b50u);
    const std::uint16_t method = u16(zip, at + 10);
    const std::uint32_t crc = u32(zip, at + 16), packed = u32(zip, at + 20), size = u32(zip, at + 24);
    const std::size_t name_length = u16(zip, at + 28), local = u32(zip, at + 42);
    const std::string name = zip.substr(at + 46, name_length);
    at += 46 + name_length;
    EXPECT_EQ(u32(zip, local), 0x04034b50u) << name;
    const std::size_t data_at = local + 30 + u16(zip, local + 26) + u16(zip, local + 28);
    std::string bytes = zip.substr(data_at, packed);
    if (method == 8) {
      std::string inflated(size, '\0');
      z_stream z{};
      inflateInit2(&z, -15);
      z.next_in = reinterpret_cast<Bytef*>(bytes.data());
      z.avail_in = static_cast<uInt>(bytes.size());
      z.next_out = reinterpret_cast<Bytef*>(inflated.data());
      z.avail_out = static_cast<uInt>(inflated.size());
      EXPECT_EQ(inflate(&z, Z_FINISH), Z_STREAM_END) << name;
      inflateEnd(&z);
      bytes = inflated;
    } else {
      EXPECT_EQ(method, 0) << name;
    }
    EXPECT_EQ(bytes.size(), size) << name;
    EXPECT_EQ(crc32(0, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())), crc) << name;
    EXPECT_EQ(bytes.substr(0, 8), std::string("\x93NUMPY\x01\x00", 8)) << name;
    const std::size_t header_length = u16(bytes, 8);
    EXPECT_EQ((10 + header_length) % 64, 0u) << name << ": array data 64-byte aligned";
    out[name] = {bytes.substr(10, header_length), bytes.substr(10 + header_length)};
  }
  return out;
}

std::vector<double> doubles(const std::string& bytes) {
  std::vector<double> v(bytes.size() / 8);
  std::memcpy(v.data(), bytes.data(), v.size() * 8);
  return v;
}

TEST(NpzExport, ArraysHoldTheClipsPositionsRotationsAndSkeleton) {
  const Clip clip = test::import_path(test::sample("07_01.amc"));
  for (const char* compress : {"false", "true"}) {
    MemoryOutputSink sink("walk.npz");
    CollectedDiagnostics diagnostics;
    test::registry().write(test::registry().exporter_for("walk.npz"), clip, sink, {{"compress", compress}}, diagnostics);
    const auto members = read_npz(sink.text());
    ASSERT_EQ(members.size(), 11u) << compress;
    const Member& positions = members.at("positions.npy");
    EXPECT_NE(positions.header.find("'descr': '<f8', 'fortran_order': False, 'shape': (316, 31, 3), }"), std::string::npos)
        << positions.header;
    const std::vector<Vec3> world = world_positions(clip);
    const std::vector<double> values = doubles(positions.data);
    ASSERT_EQ(values.size(), world.size() * 3);
    for (std::size_t k = 0; k < world.size(); ++k)
      for (int a = 0; a < 3; ++a) ASSERT_EQ(values[k * 3 + static_cast<std::size_t>(a)], world[k][a]);
    const std::vector<double> local = doubles(members.at("rotations_local.npy").data);
    const Quat& q = clip.motion.rotation(200, 5);
    EXPECT_EQ(local[(200 * 31 + 5) * 4 + 0], q.x());
    EXPECT_EQ(local[(200 * 31 + 5) * 4 + 3], q.w());
    EXPECT_NE(members.at("joint_names.npy").header.find("'descr': '<U9', 'fortran_order': False, 'shape': (31,)"), std::string::npos);
    EXPECT_EQ(members.at("parents.npy").data.size(), 31u * 4);
    EXPECT_NE(members.at("fps.npy").header.find("'shape': ()"), std::string::npos);
    EXPECT_EQ(doubles(members.at("fps.npy").data), std::vector<double>{120.0});
  }
}

TEST(NpzExport, TheSameClipGivesTheSameBytes) {
  const Clip clip = test::import_path(test::sample("09_06.bvh"));
  std::string first;
  for (int k = 0; k < 2; ++k) {
    MemoryOutputSink sink("run.npz");
    CollectedDiagnostics diagnostics;
    test::registry().write(test::registry().exporter_for("run.npz"), clip, sink, {}, diagnostics);
    if (k == 0)
      first = sink.text();
    else
      EXPECT_EQ(sink.text(), first);
  }
}

}  // namespace
}  // namespace mtk
