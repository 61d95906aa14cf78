// EXR animation textures: round trips at both pixel types, the layout as exrheader (the
// OpenEXR tool) sees it, and corrupt, truncated and foreign files.
#include <mtk/fk.hpp>

#include "test_support.hpp"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfRgbaFile.h>
#include <ImfStringAttribute.h>
#include <ImfStringVectorAttribute.h>

#include <cstdio>
#include <cstring>

namespace mtk {
namespace {

namespace fs = std::filesystem;

struct Case {
  const char* file;
  OptionValues options;
};
const std::vector<Case> cases = {{"01_01.amc", {}}, {"07_01.amc", {}}, {"09_06.bvh", {}}};

Clip from_exr(const std::string& bytes, const std::string& name = "clip.exr") { return test::import_text(bytes, name); }

void expect_same_motion(const Clip& source, const Clip& back, double tolerance) {
  ASSERT_EQ(back.skeleton.size(), source.skeleton.size());
  ASSERT_EQ(back.motion.frame_count(), source.motion.frame_count());
  EXPECT_DOUBLE_EQ(back.motion.frame_rate, source.motion.frame_rate);
  WorldError e = world_position_error(source, back);
  EXPECT_EQ(e.compared_joints, source.skeleton.size());
  EXPECT_LT(e.max, tolerance) << "worst " << e.joint << " @ frame " << e.frame;
  std::printf("%s: worst %.3g (tolerance %.3g)\n", source.metadata.name.c_str(), e.max, tolerance);
}

TEST(ExrTexture, FloatRoundTripThroughBvhEqualsTheSourceWithinFloatPrecision) {
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file);
    const Clip source = test::import_path(test::sample(c.file), c.options);
    const double height = rest_height(source.skeleton, source.metadata.up);
    const Clip back = from_exr(test::export_text(source, "exr"));
    expect_same_motion(source, back, 1e-5 * height);
    // The header holds the skeleton: names, hierarchy, layout, units.
    for (int j = 0; j < source.skeleton.size(); ++j) {
      EXPECT_EQ(back.skeleton[j].name, source.skeleton[j].name);
      EXPECT_EQ(back.skeleton[j].parent, source.skeleton[j].parent);
      EXPECT_EQ(back.skeleton[j].channels, source.skeleton[j].channels);
      EXPECT_EQ(back.skeleton[j].end_site.has_value(), source.skeleton[j].end_site.has_value());
    }
    EXPECT_EQ(back.metadata.unit_name, source.metadata.unit_name);
    EXPECT_DOUBLE_EQ(back.metadata.metres_per_unit, source.metadata.metres_per_unit);
    EXPECT_EQ(back.metadata.up, source.metadata.up);
    // ... and on to BVH: the same motion as the source's own BVH.
    const Clip via_bvh = test::import_text(test::export_text(back, "bvh"), "back.bvh", {{"unit", "cmu"}});
    const Clip direct = test::import_text(test::export_text(source, "bvh"), "direct.bvh", {{"unit", "cmu"}});
    expect_same_motion(direct, via_bvh, 1e-5 * height);
  }
}

TEST(ExrTexture, HalfRoundTripWithinOneThousandthOfHeight) {
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file);
    const Clip source = test::import_path(test::sample(c.file), c.options);
    const double height = rest_height(source.skeleton, source.metadata.up);
    const std::string half = test::export_text(source, "exr", {{"pixel", "half"}});
    EXPECT_LT(half.size(), test::export_text(source, "exr").size());
    expect_same_motion(source, from_exr(half), 1e-3 * height);
  }
}

TEST(ExrTexture, PositionsAreWorldFkPixelByPixel) {
  const Clip source = test::import_path(test::sample("09_06.bvh"));
  const fs::path path = test::temp_dir() / "walk.exr";
  test::export_path(source, path, {{"compression", "none"}});
  Imf::RgbaInputFile unused_check(path.c_str());  // a plain OpenEXR reader opens it
  (void)unused_check;
  const Clip back = test::import_path(path);
  const auto world = world_positions(source);
  const auto world_back = world_positions(back);
  ASSERT_EQ(world.size(), world_back.size());
  for (std::size_t i = 0; i < world.size(); i += 97) EXPECT_LT((world[i] - world_back[i]).norm(), 1e-4) << i;
}

// Every channel's pixels as OpenEXR's own reader decodes them, as 32-bit floats.
std::vector<std::vector<float>> decoded_pixels(const fs::path& path) {
  Imf::InputFile file(path.c_str());
  const Imath::Box2i window = file.header().dataWindow();
  const int width = window.max.x - window.min.x + 1, height = window.max.y - window.min.y + 1;
  std::vector<std::vector<float>> channels;
  Imf::FrameBuffer buffer;
  for (auto it = file.header().channels().begin(); it != file.header().channels().end(); ++it) {
    channels.emplace_back(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
    char* origin = reinterpret_cast<char*>(channels.back().data()) -
                   (static_cast<std::ptrdiff_t>(window.min.x) + static_cast<std::ptrdiff_t>(window.min.y) * width) *
                       static_cast<std::ptrdiff_t>(sizeof(float));
    buffer.insert(it.name(), Imf::Slice(Imf::FLOAT, origin, sizeof(float), sizeof(float) * static_cast<std::size_t>(width)));
  }
  file.setFrameBuffer(buffer);
  file.readPixels(window.min.y, window.max.y);
  return channels;
}

TEST(ExrTexture, ChunksMtkDeflatesDecodeInOpenExrToTheLibrarysOwnPixels) {
  // mtk packs and deflates none, ZIPS and ZIP chunks itself (in parallel): OpenEXR must
  // read them back to exactly the pixels of the file it compresses itself, and the
  // uncompressed files must be the library's bytes.
  for (const char* file : {"01_01.amc", "09_06.bvh"}) {
    const Clip source = test::import_path(test::sample(file));
    for (const char* pixel : {"float", "half"}) {
      for (const char* compression : {"none", "zips", "zip"}) {
        SCOPED_TRACE(std::string(file) + " " + pixel + " " + compression);
        const fs::path ours = test::export_path(source, test::temp_dir() / "ours.exr", {{"pixel", pixel}, {"compression", compression}});
        const fs::path library = test::export_path(source, test::temp_dir() / "library.exr",
                                                   {{"pixel", pixel}, {"compression", compression}, {"chunks", "openexr"}});
        const std::string our_bytes = test::read_file(ours), library_bytes = test::read_file(library);
        if (std::string(compression) == "none") {
          EXPECT_EQ(our_bytes, library_bytes);
        } else {
          // Deflated: smaller than the raw pixels, within 2 % of zlib's size.
          EXPECT_LT(our_bytes.size(), test::export_text(source, "exr", {{"pixel", pixel}, {"compression", "none"}}).size());
          EXPECT_NEAR(static_cast<double>(our_bytes.size()), static_cast<double>(library_bytes.size()), 0.02 * library_bytes.size());
        }
        EXPECT_EQ(decoded_pixels(ours), decoded_pixels(library));
      }
    }
  }
}

TEST(ExrTexture, ExrheaderListsBothLayersAndEveryAttribute) {
  if (!test::have_tool("exrheader")) GTEST_SKIP() << "exrheader missing (Debian package openexr, installed by scripts/install-deps.sh)";
  const Clip source = test::import_path(test::sample("07_01.amc"));
  const fs::path path = test::export_path(source, test::temp_dir() / "07_01.exr");
  const test::RunResult run = test::run_command("exrheader " + test::quote(path.string()));
  const std::string& out = run.out;
  ASSERT_EQ(run.status, 0) << out << run.err;
  for (const char* channel : {"P.R", "P.G", "P.B", "P.A", "Q.R", "Q.G", "Q.B", "Q.A"})
    EXPECT_NE(out.find(std::string(channel) + ", 32-bit floating-point"), std::string::npos) << channel << "\n" << out;
  for (const char* attribute :
       {"mtkLayoutVersion (type int): 1", "mtkFrameRate (type double): 120", "framesPerSecond (type rational): 120/1",
        "mtkJointNames (type stringvector)", "\"lfemur\"", "mtkParents (type string)", "mtkRestOffsets (type floatvector)",
        "mtkJointChannels (type stringvector)", "mtkLengthUnit (type string): \"cmu\"", "mtkMetresPerUnit (type double)",
        "mtkUpAxis (type string): \"Y\"", "mtkPositionMin (type v3f)", "mtkPositionMax (type v3f)", "compression (type compression): zip",
        "dataWindow (type box2i): (0 0) - (30 315)"})
    EXPECT_NE(out.find(attribute), std::string::npos) << attribute << "\n" << out;
}

TEST(ExrTexture, TruncatedFileFailsNamingItAndLeavesNoOutput) {
  const Clip source = test::import_path(test::sample("07_01.amc"));
  const std::string bytes = test::export_text(source, "exr");
  for (std::size_t cut : {bytes.size() / 2, bytes.size() - 10, std::size_t{300}, std::size_t{3}}) {
    SCOPED_TRACE(cut);
    Error e = test::error_of([&] { from_exr(bytes.substr(0, cut), "cut.exr"); });
    EXPECT_EQ(e.code(), ErrorCode::bad_input) << e.what();
    EXPECT_NE(std::string(e.what()).find("cut.exr"), std::string::npos) << e.what();
  }
  // Through the command line: exit status 2, and no BVH appears.
  const fs::path dir = test::temp_dir();
  test::write_file(dir / "cut.exr", bytes.substr(0, bytes.size() / 2));
  auto r = test::run_mtk({"convert", (dir / "cut.exr").string(), (dir / "out.bvh").string()});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("cut.exr"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out.bvh"));
}

TEST(ExrTexture, CorruptedPixelDataFails) {
  const Clip source = test::import_path(test::sample("07_01.amc"));
  std::string bytes = test::export_text(source, "exr");
  // Overwrite a stretch of compressed pixel blocks: zlib notices.
  for (std::size_t i = bytes.size() / 2; i < bytes.size() / 2 + 4096; ++i) bytes[i] = static_cast<char>(bytes[i] ^ 0x5a);
  Error e = test::error_of([&] { from_exr(bytes, "corrupt.exr"); });
  EXPECT_EQ(e.code(), ErrorCode::bad_input) << e.what();
  EXPECT_NE(std::string(e.what()).find("corrupt.exr"), std::string::npos);
}

TEST(ExrTexture, AttributeClaimingMoreBytesThanTheFileIsRefusedBeforeAllocating) {
  const Clip source = test::import_path(test::sample("09_06.bvh"));
  std::string bytes = test::export_text(source, "exr");
  // The first attribute: "channels\0chlist\0" then its 4-byte size.
  const std::size_t size_at = bytes.find("chlist") + 7;
  ASSERT_LT(size_at + 4, bytes.size());
  const std::int32_t huge = 0x7fffff00;
  std::memcpy(bytes.data() + size_at, &huge, 4);
  Error e = test::error_of([&] { from_exr(bytes, "huge.exr"); });
  EXPECT_EQ(e.code(), ErrorCode::bad_input);
  EXPECT_NE(std::string(e.what()).find("attribute 'channels' claims 2147483392 bytes"), std::string::npos) << e.what();
}

// OpenEXR reads a channel list or a fixed-size value by its type, not by its declared
// size: a size that disagrees would desynchronize the size check from OpenEXR's parse,
// which then allocated a later attribute's unchecked claim (285 MB from 600 bytes).
TEST(ExrTexture, AttributeWhoseSizeDisagreesWithItsTypeIsRefused) {
  const Clip source = test::import_path(test::sample("09_06.bvh"));
  const std::string exported = test::export_text(source, "exr");
  auto with_size = [&](const std::string& type, std::int32_t change) {
    std::string bytes = exported;
    const std::size_t size_at = bytes.find(type + std::string(1, '\0')) + type.size() + 1;
    std::int32_t size = 0;
    std::memcpy(&size, bytes.data() + size_at, 4);
    size += change;
    std::memcpy(bytes.data() + size_at, &size, 4);
    return bytes;
  };
  struct Edit {
    const char* type;
    std::int32_t change;
    const char* message;
  };
  for (const Edit edit : {Edit{"chlist", -20, "channel"}, Edit{"chlist", 20, "lists channels over"},
                          Edit{"box2i", -8, "of type box2i has 8 bytes, not 16"}}) {
    const char* message = edit.message;
    SCOPED_TRACE(edit.type + std::string(" ") + std::to_string(edit.change));
    Error e = test::error_of([&] { from_exr(with_size(edit.type, edit.change), "bad.exr"); });
    EXPECT_EQ(e.code(), ErrorCode::bad_input);
    EXPECT_NE(std::string(e.what()).find("corrupt or truncated EXR header"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
  }
}

TEST(ExrTexture, PlainImageWithoutAnimationIsRefusedClearly) {
  // An ordinary RGBA picture: a valid EXR, but no mtk layout in it.
  const fs::path path = test::temp_dir() / "picture.exr";
  {
    Imf::RgbaOutputFile file(path.c_str(), 4, 4, Imf::WRITE_RGBA);
    std::vector<Imf::Rgba> pixels(16, Imf::Rgba(0.5f, 0.25f, 0.125f, 1.0f));
    file.setFrameBuffer(pixels.data(), 1, 4);
    file.writePixels(4);
  }
  Error e = test::error_of([&] { test::import_path(path); });
  EXPECT_EQ(e.code(), ErrorCode::bad_input);
  EXPECT_NE(std::string(e.what()).find("mtkLayoutVersion"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find("picture.exr"), std::string::npos) << e.what();
}

// Rewrites an mtk texture with one header attribute replaced, pixels unchanged.
template <class Attribute>
std::string with_attribute(const fs::path& original, const char* name, const Attribute& value) {
  Imf::InputFile in(original.c_str());
  Imf::Header header = in.header();
  header.insert(name, value);
  const Imath::Box2i w = header.dataWindow();
  const int width = w.max.x - w.min.x + 1, height = w.max.y - w.min.y + 1;
  std::vector<float> pixels(8 * static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
  Imf::FrameBuffer buffer;
  int k = 0;
  for (auto c = header.channels().begin(); c != header.channels().end(); ++c, ++k)
    buffer.insert(c.name(),
                  Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(pixels.data() + k), 8 * sizeof(float), 8 * sizeof(float) * width));
  in.setFrameBuffer(buffer);
  in.readPixels(w.min.y, w.max.y);
  const fs::path out_path = original.parent_path() / "edited.exr";
  {
    Imf::OutputFile out(out_path.c_str(), header);
    out.setFrameBuffer(buffer);
    out.writePixels(height);
  }
  return test::read_file(out_path);
}

TEST(ExrTexture, HeaderThatDisagreesWithTheImageIsRefused) {
  const Clip source = test::import_path(test::sample("09_06.bvh"));
  const fs::path path = test::export_path(source, test::temp_dir() / "walk.exr");
  ASSERT_NO_THROW(from_exr(with_attribute(path, "mtkClipName", Imf::StringAttribute("renamed"))));

  std::vector<std::string> names;
  for (int j = 0; j + 1 < source.skeleton.size(); ++j) names.push_back(source.skeleton[j].name);
  Error e = test::error_of([&] { from_exr(with_attribute(path, "mtkJointNames", Imf::StringVectorAttribute(names)), "short.exr"); });
  EXPECT_NE(std::string(e.what()).find("joints"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find("short.exr"), std::string::npos) << e.what();

  std::string parents = "-1";
  for (int j = 1; j < source.skeleton.size(); ++j) parents += " " + std::to_string(j + 1);  // children before parents
  e = test::error_of([&] { from_exr(with_attribute(path, "mtkParents", Imf::StringAttribute(parents)), "loop.exr"); });
  EXPECT_NE(std::string(e.what()).find("parents come before their children"), std::string::npos) << e.what();

  e = test::error_of([&] { from_exr(with_attribute(path, "mtkLayoutVersion", Imf::IntAttribute(2)), "future.exr"); });
  EXPECT_EQ(e.code(), ErrorCode::unsupported);
  EXPECT_NE(std::string(e.what()).find("layout version 2"), std::string::npos) << e.what();
}

}  // namespace
}  // namespace mtk
