// Hostile files and careless use, each built here: what an attacker or a tired user hands
// mtk must end in a clear message and a non-zero exit, never a crash, a memory bomb or a
// lost file. Every command runs as its own process, measured (peak RSS, wall time) against
// what its input could justify: at most 20x the input's size + 50 MB, 10 s per MB.
#include <mtk/error.hpp>
#include <mtk/io.hpp>
#include <mtk/plugin/registry.hpp>

#include "test_support.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <ctime>
#include <fstream>
#include <functional>
#include <limits>
#include <thread>
#include <tuple>

namespace mtk {
namespace {

namespace fs = std::filesystem;
using test::read_file;
using test::sample;
using test::temp_dir;
using test::write_file;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

struct Measured {
  int status = -1;  // exit status, or 128 + signal
  std::string out, err;
  double peak_mb = 0;
  double seconds = 0;
};

// Runs mtk with `args` (stdin from `input`, or /dev/null), measuring the child alone.
Measured run_measured(const std::vector<std::string>& args, const std::string& input = "/dev/null") {
  const fs::path dir = temp_dir();
  const fs::path out = dir / "out.txt", err = dir / "err.txt";
  std::vector<std::string> argv{MTK_BINARY};
  argv.insert(argv.end(), args.begin(), args.end());
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    int in = ::open(input.c_str(), O_RDONLY);
    int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(in, 0), dup2(o, 1), dup2(e, 2);
    std::vector<char*> raw;
    for (auto& a : argv) raw.push_back(a.data());
    raw.push_back(nullptr);
    execv(raw[0], raw.data());
    _exit(127);
  }
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  Measured m;
  m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  m.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  m.peak_mb = usage.ru_maxrss / 1024.0;
  m.out = read_file(out);
  m.err = read_file(err);
  return m;
}

// Asserts the run stayed within what its input justifies, and records it.
#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define MTK_UNDER_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define MTK_UNDER_ASAN 1
#endif

void expect_proportionate(const Measured& m, std::size_t input_bytes, const std::string& what) {
  const double mb = input_bytes / 1e6;
  const double budget = 20 * mb + 50;
#ifndef MTK_UNDER_ASAN  // the sanitizers' shadow memory and slowdown are not mtk's
  EXPECT_LE(m.peak_mb, budget) << what << ": peak RSS " << m.peak_mb << " MB for " << input_bytes << " input bytes";
  EXPECT_LE(m.seconds, 10 * std::max(mb, 1.0)) << what << ": " << m.seconds << " s";
#endif
  // One line per input for the table in docs/reliability.md: build/bin/hostile_tests | grep '^\[ hostile'.
  std::printf("[ hostile ] %-44s %9zu bytes %7.1f MB peak %6.2f s  %.3f of the bound\n", what.c_str(), input_bytes, m.peak_mb, m.seconds,
              m.peak_mb / budget);
}

void expect_clean_refusal(const Measured& m, const std::string& file, const std::string& why) {
  EXPECT_EQ(m.status, 2) << m.err;
  EXPECT_TRUE(contains(m.err, file)) << "names the file: " << m.err;
  EXPECT_TRUE(contains(m.err, why)) << m.err;
}

std::string repeat(const std::string& s, std::size_t n) {
  std::string out;
  out.reserve(s.size() * n);
  for (std::size_t i = 0; i < n; ++i) out += s;
  return out;
}

void put_u32(std::string& out, std::uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); }

// A binary glTF container around `json` (and an optional BIN chunk), lengths right.
std::string glb(std::string json, const std::string& bin = "") {
  while (json.size() % 4) json += ' ';
  std::string out = "glTF";
  put_u32(out, 2);
  put_u32(out, static_cast<std::uint32_t>(12 + 8 + json.size() + (bin.empty() ? 0 : 8 + bin.size())));
  put_u32(out, static_cast<std::uint32_t>(json.size()));
  put_u32(out, 0x4E4F534A);
  out += json;
  if (!bin.empty()) {
    put_u32(out, static_cast<std::uint32_t>(bin.size()));
    put_u32(out, 0x004E4942);
    out += bin;
  }
  return out;
}

// A glTF with one node animated by a rotation sampler with these key times; `outputs`
// quaternions (4 floats each) follow the times in the buffer.
std::string animated_gltf(const std::vector<float>& times, std::size_t outputs, const std::string& interpolation = "LINEAR",
                          const std::string& extras = "") {
  std::string bin(reinterpret_cast<const char*>(times.data()), times.size() * 4);
  for (std::size_t k = 0; k < outputs; ++k) {
    const float q[4] = {0, 0, 0, 1};
    bin.append(reinterpret_cast<const char*>(q), 16);
  }
  static const char* alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string b64;
  for (std::size_t i = 0; i < bin.size(); i += 3) {
    std::uint32_t v = static_cast<unsigned char>(bin[i]) << 16;
    if (i + 1 < bin.size()) v |= static_cast<unsigned char>(bin[i + 1]) << 8;
    if (i + 2 < bin.size()) v |= static_cast<unsigned char>(bin[i + 2]);
    b64 += alphabet[(v >> 18) & 63];
    b64 += alphabet[(v >> 12) & 63];
    b64 += i + 1 < bin.size() ? alphabet[(v >> 6) & 63] : '=';
    b64 += i + 2 < bin.size() ? alphabet[v & 63] : '=';
  }
  const std::size_t t = times.size();
  const float lo = *std::min_element(times.begin(), times.end()), hi = *std::max_element(times.begin(), times.end());
  return R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],)"
         R"("nodes":[{"name":"hips","children":[1]},{"name":"spine","translation":[0,1,0],"children":[2]},{"name":"head","translation":[0,0.5,0]}],)"
         R"("buffers":[{"byteLength":)" +
         std::to_string(bin.size()) + R"(,"uri":"data:application/octet-stream;base64,)" + b64 +
         R"("}],)"
         R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":)" +
         std::to_string(t * 4) + R"(},{"buffer":0,"byteOffset":)" + std::to_string(t * 4) + R"(,"byteLength":)" +
         std::to_string(outputs * 16) +
         R"(}],)"
         R"("accessors":[{"bufferView":0,"componentType":5126,"count":)" +
         std::to_string(t) + R"(,"type":"SCALAR","min":[)" + std::to_string(lo) + "],\"max\":[" + std::to_string(hi) +
         R"(]},{"bufferView":1,"componentType":5126,"count":)" + std::to_string(outputs) +
         R"(,"type":"VEC4"}],)"
         R"("animations":[{"channels":[{"sampler":0,"target":{"node":1,"path":"rotation"}}],"samplers":[{"input":0,"output":1,"interpolation":")" +
         interpolation + R"("}]}])" + (extras.empty() ? "" : R"(,"extras":)" + extras) + "}";
}

// A BVH of `joints` chained joints; only the root animates, with `channels` channels.
std::string wide_bvh(int joints, int channels, long long frames, const std::string& rows) {
  std::string out = "HIERARCHY\nROOT j0\n{\n  OFFSET 0 0 0\n  CHANNELS " + std::to_string(channels);
  const char* names[] = {" Yrotation", " Xposition", " Yposition", " Zposition", " Zrotation", " Xrotation"};
  for (int c = 0; c < channels; ++c) out += names[c];
  out += "\n";
  for (int j = 1; j < joints; ++j) out += "  JOINT j" + std::to_string(j) + "\n  {\n    OFFSET 0 1 0\n  }\n";
  out += "}\nMOTION\nFrames: " + std::to_string(frames) + "\nFrame Time: 0.0333333\n" + rows;
  return out;
}

// ---- crashes ------------------------------------------------------------------------------

TEST(HostileInput, GlbWhoseJsonNestsDeeplyIsRefusedBeforeAssimpSeesIt) {
  const fs::path dir = temp_dir();
  const std::string nested = repeat("[", 300000) + repeat("]", 300000);
  write_file(dir / "deep.glb", glb(nested));
  Measured m = run_measured({"info", (dir / "deep.glb").string()});
  expect_clean_refusal(m, "deep.glb", "nest deeper than 1000 levels");
  expect_proportionate(m, fs::file_size(dir / "deep.glb"), "glb nesting 300,000 arrays");
  // A valid animated file with such "extras", as a .gltf and inside a .glb.
  const std::string json = animated_gltf({0, 1}, 2, "LINEAR", repeat("[", 200000) + repeat("]", 200000));
  write_file(dir / "extras.gltf", json);
  write_file(dir / "extras.glb", glb(json));
  for (const char* name : {"extras.gltf", "extras.glb"}) {
    m = run_measured({"convert", (dir / name).string(), (dir / "out.bvh").string()});
    expect_clean_refusal(m, name, "nest deeper than 1000 levels");
    EXPECT_FALSE(fs::exists(dir / "out.bvh"));
  }
  // The same file with shallow extras reads: the guard refuses depth, not extras.
  write_file(dir / "fine.gltf", animated_gltf({0, 1}, 2, "LINEAR", "[[1],[2]]"));
  m = run_measured({"info", (dir / "fine.gltf").string()});
  EXPECT_EQ(m.status, 0) << m.err;
}

TEST(HostileInput, ModelWhoseHeaderNestsDeeplyIsRefused) {
  std::string model = read_file(fs::path(MTK_SOURCE_DIR) / "plugins/vrnn/models/cmu.vrnn");
  constexpr std::size_t prefix = 28;
  std::uint32_t header_size = 0;
  std::memcpy(&header_size, model.data() + 12, 4);
  std::string header = model.substr(prefix, header_size);
  const std::string blobs = model.substr(prefix + header_size);
  header = "{\"state\":" + repeat("[", 200000) + repeat("]", 200000) + "," + header.substr(1);
  header_size = static_cast<std::uint32_t>(header.size());
  std::string body = header + blobs;
  const auto crc =
      static_cast<std::uint32_t>(crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(body.data()), static_cast<uInt>(body.size())));
  std::string file = model.substr(0, 12);
  put_u32(file, header_size);
  file += model.substr(16, 8);
  put_u32(file, crc);
  file += body;
  const fs::path dir = temp_dir();
  write_file(dir / "deep.vrnn", file);
  Measured m = run_measured({"synth", "vrnn", "--model", (dir / "deep.vrnn").string(), "--frames", "8", "-o", (dir / "x.bvh").string()});
  expect_clean_refusal(m, "deep.vrnn", "nest deeper than 64 levels");
  expect_proportionate(m, file.size(), "model header nesting 200,000 arrays");
  EXPECT_FALSE(fs::exists(dir / "x.bvh"));
}

// The bundled model with its JSON header rewritten by `edit`, the checksum made right again.
std::string model_with_header(const std::function<std::string(std::string)>& edit) {
  const std::string model = read_file(fs::path(MTK_SOURCE_DIR) / "plugins/vrnn/models/cmu.vrnn");
  constexpr std::size_t prefix = 28;
  std::uint32_t header_size = 0;
  std::memcpy(&header_size, model.data() + 12, 4);
  const std::string header = edit(model.substr(prefix, header_size)), blobs = model.substr(prefix + header_size);
  const std::string body = header + blobs;
  const auto crc =
      static_cast<std::uint32_t>(crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(body.data()), static_cast<uInt>(body.size())));
  std::string file = model.substr(0, 12);
  put_u32(file, static_cast<std::uint32_t>(header.size()));
  file += model.substr(16, 8);
  put_u32(file, crc);
  return file + body;
}

TEST(HostileInput, LenientAcceptancesAreRefused) {
  const fs::path dir = temp_dir();
  // A model size past 32 bits was read as its low bits (4294967297 as 1).
  write_file(dir / "wide.vrnn", model_with_header([](std::string h) {
               const std::size_t at = h.find("\"psi\": 64");
               return h.replace(at, 9, "\"psi\": 4294967297");
             }));
  // What generation reads back from the record failed later, naming no file.
  write_file(dir / "record.vrnn", model_with_header([](std::string h) {
               const std::size_t at = h.find("\"temperature\": "), end = h.find_first_of(",}", at);
               return h.replace(at, end - at, "\"temperature\": \"hot\"");
             }));
  for (const auto& [name, why] : {std::pair<std::string, std::string>{"wide.vrnn", "psi is 4294967297, outside"},
                                  {"record.vrnn", "model record: temperature is \"hot\""}}) {
    Measured m = run_measured({"synth", "vrnn", "--model", (dir / name).string(), "--frames", "8", "-o", (dir / "x.bvh").string()});
    expect_clean_refusal(m, name, why);
    EXPECT_FALSE(fs::exists(dir / "x.bvh"));
  }
  // A GIF at 1e-300 fps asked for a 95 MB file.
  Measured m = run_measured({"convert", sample("07_01.amc").string(), (dir / "x.gif").string(), "--opt", "out.fps=1e-300"});
  EXPECT_EQ(m.status, 1) << m.err;
  EXPECT_TRUE(contains(m.err, "must be from 0.01 to 100")) << m.err;
  EXPECT_FALSE(fs::exists(dir / "x.gif"));
}

TEST(HostileInput, ABatchOutlivesAFileThatCrashesItsConverter) {
  // Workers convert file after file: with one job, the worker that crashes on boom.crash
  // has converted a.bvh before it, and a fresh one converts the files after it.
  const fs::path in = temp_dir();
  fs::copy_file(sample("09_06.bvh"), in / "a.bvh");
  fs::copy_file(sample("09_06.bvh"), in / "c.bvh");
  fs::copy_file(sample("09_06.bvh"), in / "z.bvh");
  write_file(in / "boom.crash", "anything");
  for (const char* jobs : {"1", "2"}) {
    const fs::path out = temp_dir() / "converted";
    Measured m = run_measured(
        {"--plugin-path", std::string(MTK_TEST_PLUGIN_DIR) + "/hostile", "convert", in.string(), out.string(), "--to", "bvh", "-j", jobs});
    EXPECT_EQ(m.status, 2) << m.err;
    EXPECT_TRUE(contains(m.err, "converted 3 of 4 files")) << jobs << " jobs: " << m.err;
    EXPECT_TRUE(contains(m.err, "boom.crash: crashed (signal ")) << m.err;  // 11; ASan turns it into 6
    for (const char* name : {"a.bvh", "c.bvh", "z.bvh"}) EXPECT_TRUE(fs::exists(out / name)) << jobs << " jobs: " << name;
    EXPECT_FALSE(fs::exists(out / "boom.bvh"));
  }
}

TEST(HostileInput, AssimpIsHandedTerminatedCopies) {
  // Found by fuzz_glb from an empty corpus: Assimp's format detection ran strlen one byte
  // past the buffer. Under the sanitizers this test (and the regression corpus) catches it.
  const fs::path dir = temp_dir();
  for (const std::string& bytes : {std::string("metricm.etRicmx "), std::string("vmetric ")}) {
    write_file(dir / "detect.glb", bytes);
    Measured m = run_measured({"info", (dir / "detect.glb").string()});
    EXPECT_EQ(m.status, 2) << m.err;
    EXPECT_TRUE(contains(m.err, "detect.glb")) << m.err;
    CollectedDiagnostics d;
    Error e = test::error_of([&] {
      InputSource source = InputSource::from_memory(bytes, "detect.glb");
      test::registry().read(test::registry().importer_for(source, "assimp"), source, {}, d);
    });
    EXPECT_EQ(e.code(), ErrorCode::bad_input);
  }
}

// ---- what Assimp reads beside a file, and what crashes it ------------------------------------

// animated_gltf's file with its buffer in a file of its own at `uri`; returns the JSON and
// writes the buffer's bytes to `bin`.
std::string gltf_with_buffer_file(const std::string& uri, const fs::path& bin) {
  std::string json = animated_gltf({0, 1}, 2);
  const std::size_t begin = json.find("\"uri\":\"data:");
  const std::size_t end = json.find('"', begin + 7);
  const std::string b64 = json.substr(json.find("base64,", begin) + 7, end - json.find("base64,", begin) - 7);
  std::string bytes;
  std::uint32_t acc = 0;
  int bits = 0;
  for (char c : b64) {
    if (c == '=') break;
    const char* alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    acc = (acc << 6) | static_cast<std::uint32_t>(std::strchr(alphabet, c) - alphabet);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      bytes += static_cast<char>((acc >> bits) & 0xff);
    }
  }
  if (!bin.empty()) write_file(bin, bytes);
  return json.substr(0, begin) + "\"uri\":\"" + uri + "\"" + json.substr(end + 1);
}

TEST(HostileInput, ReferencesAreReadOnlyInsideTheInputsFolder) {
  const fs::path root = temp_dir();
  const fs::path dir = root / "mocap";
  fs::create_directories(dir / "sub");
  const std::string secret = "TOP SECRET: the launch codes are 0000";
  write_file(root / "secret.bin", secret + std::string(36, 'x'));
  // A buffer inside the folder (and below) reads, as before.
  write_file(dir / "fine.gltf", gltf_with_buffer_file("sub/anim.bin", dir / "sub" / "anim.bin"));
  Measured m = run_measured({"convert", (dir / "fine.gltf").string(), (root / "fine.npz").string()});
  EXPECT_EQ(m.status, 0) << m.err;
  // An absolute path, a ../ chain and a link leading out are refused, naming the reference.
  fs::create_symlink(root / "secret.bin", dir / "sub" / "link.bin");
  for (const std::string& uri : {(root / "secret.bin").string(), std::string("../secret.bin"), std::string("sub/../../secret.bin"),
                                 std::string("sub/link.bin"), std::string("%2e%2e/secret.bin")}) {
    write_file(dir / "leak.gltf", gltf_with_buffer_file(uri, ""));
    m = run_measured({"convert", (dir / "leak.gltf").string(), (root / "leak.npz").string()});
    EXPECT_EQ(m.status, 2) << uri << ": " << m.err;
    EXPECT_TRUE(contains(m.err, "leak.gltf")) << m.err;
    EXPECT_TRUE(contains(m.err, "outside the folder") || contains(m.err, "Assimp cannot read")) << uri << ": " << m.err;
    EXPECT_FALSE(fs::exists(root / "leak.npz")) << uri;
    EXPECT_FALSE(contains(m.err + m.out, "TOP SECRET"));
  }
  // Also in a folder batch run from elsewhere.
  write_file(dir / "leak.gltf", gltf_with_buffer_file("../secret.bin", ""));
  m = run_measured({"convert", dir.string(), (root / "out").string(), "--to", "npz"});
  EXPECT_EQ(m.status, 2) << m.err;
  EXPECT_TRUE(contains(m.err, "leak.gltf: it refers to '")) << m.err;
  EXPECT_FALSE(fs::exists(root / "out" / "leak.npz"));
  // The user may widen the root on purpose.
  m = run_measured({"info", (dir / "leak.gltf").string(), "--opt", "external_root=" + root.string()});
  EXPECT_FALSE(contains(m.err, "outside the folder")) << m.err;
  // A FIFO or a device is never opened: no hang.
  ASSERT_EQ(::mkfifo((dir / "fifo.bin").c_str(), 0600), 0);
  fs::create_symlink("/dev/zero", dir / "zero.bin");
  for (const char* uri : {"fifo.bin", "zero.bin"}) {
    write_file(dir / "odd.gltf", gltf_with_buffer_file(uri, ""));
    m = run_measured({"info", (dir / "odd.gltf").string()});
    EXPECT_EQ(m.status, 2) << uri << ": " << m.err;
    // The link to /dev/zero leads outside the folder as well.
    EXPECT_TRUE(contains(m.err, "which is not a regular file") || contains(m.err, "outside the folder")) << m.err;
    EXPECT_LT(m.seconds, 5);
  }
  // Read from standard input, a file has no folder: references are refused.
  write_file(dir / "fine.gltf", gltf_with_buffer_file("sub/anim.bin", ""));
  m = run_measured({"info", "-", "--from", "assimp"}, (dir / "fine.gltf").string());
  EXPECT_EQ(m.status, 2) << m.err;
  EXPECT_TRUE(contains(m.err, "no folder to read it from")) << m.err;
}

std::string deep_binary_fbx(int depth, bool wide) {
  const std::size_t word = wide ? 8 : 4, head = 3 * word + 1 + 1, sentinel = 3 * word + 1;
  std::string out = std::string("Kaydara FBX Binary  ") + '\0' + '\x1a' + '\0';
  put_u32(out, wide ? 7500 : 7400);
  auto put_word = [&](std::uint64_t v) { out.append(reinterpret_cast<const char*>(&v), word); };
  std::size_t at = out.size();
  for (int d = 0; d <= depth; ++d) {
    const std::size_t size = head * static_cast<std::size_t>(depth - d + 1) + sentinel * static_cast<std::size_t>(depth - d);
    put_word(at + size);
    put_word(0);
    put_word(0);
    out += '\x01';
    out += 'N';
    at += head;
  }
  out += std::string(sentinel * static_cast<std::size_t>(depth + 1), '\0');
  return out;
}

// NODE chunks each holding the next: a NODE is its name, 40 bytes of transform, then its
// children, so the file is the chunk headers one after another (written so, not by
// wrapping strings, which took minutes under the sanitizers).
std::string deep_b3d(int depth) {
  std::string out = "BB3D";
  put_u32(out, static_cast<std::uint32_t>(4 + 50 * depth));
  put_u32(out, 1);
  for (int d = 0; d < depth; ++d) {
    out += "NODE";
    put_u32(out, static_cast<std::uint32_t>(42 + 50 * (depth - 1 - d)));
    out += std::string("n") + '\0' + std::string(40, '\0');
  }
  return out;
}

// Writes what `make` returns to `path` and gives its size, keeping nothing in this process:
// a child forked from a large test process starts with its pages, and peak RSS would count
// them.
std::size_t write_generated(const fs::path& path, const std::function<std::string()>& make) {
  std::string bytes = make();
  write_file(path, bytes);
  return bytes.size();
}

TEST(HostileInput, FilesThatWouldCrashAssimpAreRefusedByName) {
  const fs::path dir = temp_dir();
  const std::vector<std::tuple<std::string, std::function<std::string()>, std::string>> cases = {
      {"deep.fbx", [] { return deep_binary_fbx(100000, false); }, "FBX records nest deeper than 1000 levels"},
      {"deep75.fbx", [] { return deep_binary_fbx(50000, true); }, "FBX records nest deeper than 1000 levels"},
      {"ascii.fbx", [] { return "; FBX 7.4.0 project file\n" + repeat("A: {\n", 200000) + repeat("}\n", 200000); },
       "FBX braces nest deeper"},
      // A comment opening a quote hid the braces from a check that knew JSON's strings.
      {"comment.x", [] { return "xof 0302txt 0032\n" + repeat("Frame a { // \"\n", 200000) + repeat("}\n", 200000); },
       ".x braces nest deeper"},
      {"binary.x",
       [] {
         std::string x = "xof 0302bin 0032";
         const char token[] = {1, 0, 5, 0, 0, 0, 'F', 'r', 'a', 'm', 'e', 0x0a, 0};
         for (int k = 0; k < 200000; ++k) x.append(token, sizeof token);
         return x;
       },
       ".x braces nest deeper"},
      // A quoted "/>" ended the tags early for a check that did not know attributes.
      {"attributes.dae",
       [] {
         return "<?xml version=\"1.0\"?><COLLADA version=\"1.4.1\">" + repeat("<node name=\"/>\">", 200000) + repeat("</node>", 200000) +
                "</COLLADA>";
       },
       "XML elements nest deeper"},
      {"chain.gltf",
       [] {
         std::string chain = R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[)";
         for (int n = 0; n < 100000; ++n) chain += (n ? "," : "") + std::string("{\"children\":[") + std::to_string(n + 1) + "]}";
         return chain + R"(,{"name":"last"}]})";
       },
       "nodes nest deeper than 1000 levels"},
      {"deep.b3d", [] { return deep_b3d(100000); }, "B3D chunks nest deeper"},
  };
  for (const auto& [name, make, why] : cases) {
    const std::size_t size = write_generated(dir / name, make);
    // FBX has mtk's own reader now; Assimp's still reads it with --from assimp, behind the
    // same checks. Both refuse.
    const bool fbx = name.ends_with(".fbx");
    Measured m =
        run_measured(fbx ? std::vector<std::string>{"convert", (dir / name).string(), (dir / "out.bvh").string(), "--from", "assimp"}
                         : std::vector<std::string>{"convert", (dir / name).string(), (dir / "out.bvh").string()});
    expect_clean_refusal(m, name, why);
    expect_proportionate(m, size, name);
    EXPECT_FALSE(fs::exists(dir / "out.bvh"));
    if (fbx) {
      m = run_measured({"convert", (dir / name).string(), (dir / "out.bvh").string()});
      expect_clean_refusal(m, name, "nested more than 64 deep");
      expect_proportionate(m, size, name + " (mtk's reader)");
      EXPECT_FALSE(fs::exists(dir / "out.bvh"));
    }
  }
}

TEST(HostileInput, ACrashInsideAssimpEndsAsAnErrorNamingTheFile) {
  // A negative count trips an assertion in Assimp's COLLADA loader (SIGABRT): no check of
  // mtk's knows every such spot, so Assimp reads in a child process and its crash is a
  // message, in a single-file run as in a batch.
  const fs::path dir = temp_dir();
  const std::string dae = R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <library_animations><animation id="a">
    <source id="t"><float_array id="t-array" count="-3">0 1 2</float_array>
      <technique_common><accessor source="#t-array" count="-3" stride="1"><param name="TIME" type="float"/></accessor></technique_common></source>
    <sampler id="s"><input semantic="INPUT" source="#t"/><input semantic="OUTPUT" source="#t"/></sampler>
    <channel source="#s" target="j/transform"/>
  </animation></library_animations>
  <library_visual_scenes><visual_scene id="v"><node id="j" sid="j" type="JOINT"><matrix sid="transform">1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1</matrix></node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#v"/></scene>
</COLLADA>
)";
  write_file(dir / "negative.dae", dae);
  Measured m = run_measured({"info", (dir / "negative.dae").string()});
  expect_clean_refusal(m, "negative.dae", "Assimp crashed reading this file (signal ");
  fs::copy_file(sample("09_06.bvh"), dir / "fine.bvh");
  m = run_measured({"convert", dir.string(), (dir / "out").string(), "--to", "bvh"});
  EXPECT_EQ(m.status, 2) << m.err;
  EXPECT_TRUE(contains(m.err, "converted 1 of 2 files")) << m.err;
  EXPECT_TRUE(fs::exists(dir / "out" / "fine.bvh"));
  // From the library too: the calling process survives.
  CollectedDiagnostics d;
  Error e = test::error_of([&] { test::import_path(dir / "negative.dae"); });
  EXPECT_EQ(e.code(), ErrorCode::bad_input);
  EXPECT_TRUE(contains(e.message(), "crashed")) << e.what();
}

// ---- memory and time out of proportion -----------------------------------------------------

TEST(HostileInput, BvhOfManyStillJointsCannotAskForGigabytes) {
  const fs::path dir = temp_dir();
  // Rows of garbage, as many as Frames: declares, so the file can back its count.
  write_file(dir / "wide.bvh", wide_bvh(2000, 1, 30000, repeat("x\n", 30000)));
  Measured m = run_measured({"info", (dir / "wide.bvh").string()});
  expect_clean_refusal(m, "wide.bvh", "over the memory budget");
  EXPECT_TRUE(contains(m.err, "30000 frames x 2000 joints")) << "says what the file asks for: " << m.err;
  expect_proportionate(m, fs::file_size(dir / "wide.bvh"), "BVH 2000 still joints, Frames: 30000");
  // Raising the budget is the user's call, and then the rows are read (and here refused).
  m = run_measured({"info", (dir / "wide.bvh").string(), "--opt", "max-memory=4000"});
  EXPECT_EQ(m.status, 2);
  EXPECT_TRUE(contains(m.err, "wide.bvh:")) << m.err;
}

TEST(HostileInput, AmcOfBareFrameNumbersCannotAskForGigabytes) {
  const fs::path dir = temp_dir();
  std::string frames = ":FULLY-SPECIFIED\n:DEGREES\n";
  for (int f = 1; f <= 300000; ++f) frames += std::to_string(f) + "\n";
  write_file(dir / "01_99.amc", frames);
  fs::copy_file(sample("01.asf"), dir / "01.asf");
  Measured m = run_measured({"convert", (dir / "01_99.amc").string(), (dir / "out.bvh").string()});
  expect_clean_refusal(m, "01_99.amc", "over the memory budget");
  expect_proportionate(m, frames.size(), "AMC of 300,000 bare frame numbers");
  // 5,000 bones and 10,000 bare frames.
  std::string asf =
      ":version 1.10\n:name wide\n:units\n  mass 1.0\n  length 0.45\n  angle deg\n:root\n  order TX TY TZ RX RY RZ\n  axis XYZ\n"
      "  position 0 0 0\n  orientation 0 0 0\n:bonedata\n";
  std::string hierarchy = ":hierarchy\n  begin\n    root";
  for (int b = 0; b < 5000; ++b) {
    asf += "  begin\n    id " + std::to_string(b + 1) + "\n    name b" + std::to_string(b) +
           "\n    direction 0 1 0\n    length 1\n    axis 0 0 0 XYZ\n    dof rx\n    limits (-180 180)\n  end\n";
    hierarchy += " b" + std::to_string(b);
  }
  asf += hierarchy + "\n  end\n";
  write_file(dir / "wide.asf", asf);
  frames = ":FULLY-SPECIFIED\n:DEGREES\n";
  for (int f = 1; f <= 10000; ++f) frames += std::to_string(f) + "\n";
  write_file(dir / "wide_01.amc", frames);
  m = run_measured({"convert", (dir / "wide_01.amc").string(), "--skeleton", (dir / "wide.asf").string(), (dir / "wide.bvh").string()});
  expect_clean_refusal(m, "wide_01.amc", "10000 frames x 5001 joints");
  expect_proportionate(m, frames.size() + asf.size(), "ASF 5,000 bones + AMC 10,000 bare frames");
  for (const auto& item : fs::directory_iterator(dir)) EXPECT_FALSE(contains(item.path().filename().string(), ".mtk-")) << "temporary left";
}

TEST(HostileInput, DeclaredSizesAreCountedAgainstTheBudgetBeforeAnythingUnpacks) {
  const fs::path dir = temp_dir();
  const std::vector<std::tuple<std::string, std::function<std::string()>, std::string>> cases = {
      // An FBX array of 20 million doubles, deflated to 155 KB.
      {"bomb.fbx",
       [] {
         const std::string zeros(8u * 20000000u, '\0');
         std::string packed(compressBound(static_cast<uLong>(zeros.size())), '\0');
         uLongf packed_size = static_cast<uLongf>(packed.size());
         compress2(reinterpret_cast<Bytef*>(packed.data()), &packed_size, reinterpret_cast<const Bytef*>(zeros.data()),
                   static_cast<uLong>(zeros.size()), 9);
         packed.resize(packed_size);
         std::string properties = "d";
         put_u32(properties, 20000000);
         put_u32(properties, 1);
         put_u32(properties, static_cast<std::uint32_t>(packed.size()));
         properties += packed;
         std::string fbx = std::string("Kaydara FBX Binary  ") + '\0' + '\x1a' + '\0';
         put_u32(fbx, 7400);
         const std::string name = "Vertices";
         put_u32(fbx, static_cast<std::uint32_t>(27 + 13 + name.size() + properties.size()));
         put_u32(fbx, 1);
         put_u32(fbx, static_cast<std::uint32_t>(properties.size()));
         fbx += static_cast<char>(name.size());
         return fbx + name + properties + std::string(13, '\0');
       },
       "its arrays unpack to 160 MB, over the memory budget"},
      // A compressed .x whose 10,000 empty MSZIP blocks Assimp reserves 32 KB each for.
      {"blocks.x",
       [] {
         std::string tzip = "xof 0302tzip0032" + std::string(6, '\0');
         for (int b = 0; b < 10000; ++b) tzip += std::string("\0\0CK", 4);
         return tzip;
       },
       "its compressed blocks unpack to 328 MB, over the memory budget"},
  };
  for (const auto& [file, make, why] : cases) {
    const std::size_t size = write_generated(dir / file, make);
    const bool fbx = file.ends_with(".fbx");
    Measured m = run_measured(fbx ? std::vector<std::string>{"info", (dir / file).string(), "--from", "assimp"}
                                  : std::vector<std::string>{"info", (dir / file).string()});
    expect_clean_refusal(m, file, why);
    expect_proportionate(m, size, file);
    if (fbx) {  // mtk's reader inflates only the curves it samples: the bomb stays packed
      m = run_measured({"info", (dir / file).string()});
      expect_clean_refusal(m, file, "no skeleton in the file");
      expect_proportionate(m, size, file + " (mtk's reader)");
    }
  }
  // 15 MB of empty JSON objects: read as a stream, nothing is kept of them.
  for (const std::string& where : {std::string("extras"), std::string("nodes")}) {
    const std::size_t size = write_generated(dir / "objects.gltf", [&] {
      std::string json = R"({"asset":{"version":"2.0"},")" + where + R"(":[)";
      json.reserve(15000100);
      for (int k = 0; k < 5000000; ++k) json += k ? ",{}" : "{}";
      return json + "]}";
    });
    Measured m = run_measured({"info", (dir / "objects.gltf").string()});
    EXPECT_EQ(m.status, 2) << m.err;
    EXPECT_TRUE(contains(m.err, "objects.gltf")) << m.err;
    expect_proportionate(m, size, "glTF of 5,000,000 {} in " + where);
  }
}

TEST(HostileInput, KeysThatGoBackInTimeAreRefused) {
  // mtk's own FBX with one KeyTime wrapped past the int64 range: Assimp takes it as it
  // comes, and the clip would have read with wrong rotations and no word.
  const fs::path dir = temp_dir();
  Measured m = run_measured({"convert", sample("09_06.bvh").string(), (dir / "run.fbx").string(), "--opt", "mesh=none"});
  ASSERT_EQ(m.status, 0) << m.err;
  std::string fbx = read_file(dir / "run.fbx");
  const std::size_t key_time = fbx.find("KeyTime");
  ASSERT_NE(key_time, std::string::npos);
  const std::size_t array = key_time + 7;  // 'l', count, encoding, byte length, values
  ASSERT_EQ(fbx[array], 'l');
  std::uint32_t encoding = 0;
  std::memcpy(&encoding, fbx.data() + array + 5, 4);
  ASSERT_EQ(encoding, 0u) << "the writer stores key times raw";
  const std::int64_t wrapped = std::numeric_limits<std::int64_t>::min() + 5;
  std::memcpy(fbx.data() + array + 13 + 8 * 3, &wrapped, 8);  // the fourth key
  write_file(dir / "wrapped.fbx", fbx);
  m = run_measured({"info", (dir / "wrapped.fbx").string(), "--from", "assimp"});
  EXPECT_EQ(m.status, 2) << m.err;
  EXPECT_TRUE(contains(m.err, "wrapped.fbx")) << m.err;
  EXPECT_TRUE(contains(m.err, "go back at key 3 (769769300 then -9223372036854775803 ticks)")) << m.err;
  m = run_measured({"info", (dir / "wrapped.fbx").string()});  // mtk's own reader
  EXPECT_EQ(m.status, 2) << m.err;
  EXPECT_TRUE(contains(m.err, "wrapped.fbx")) << m.err;
  EXPECT_TRUE(contains(m.err, "key times do not increase (key 4)")) << m.err;
}

TEST(HostileInput, AGlbBufferLongerThanItsBinChunkIsRefused) {
  const fs::path dir = temp_dir();
  // animated_gltf's buffer moved into the BIN chunk, and declared 1,000 bytes longer than it.
  const fs::path bin = dir / "anim.bin";
  std::string json = gltf_with_buffer_file("x", bin);
  const std::string bytes = read_file(bin);
  json.replace(json.find(",\"uri\":\"x\""), 10, "");
  const std::string declared = "\"byteLength\":" + std::to_string(bytes.size());
  json.replace(json.find(declared), declared.size(), "\"byteLength\":" + std::to_string(bytes.size() + 1000));
  write_file(dir / "long.glb", glb(json, bytes));
  Measured m = run_measured({"info", (dir / "long.glb").string()});
  expect_clean_refusal(
      m, "long.glb",
      "buffer 0 declares " + std::to_string(bytes.size() + 1000) + " bytes, the BIN chunk holds " + std::to_string(bytes.size()));
  // Declared right, the same file reads.
  const std::string long_declared = "\"byteLength\":" + std::to_string(bytes.size() + 1000);
  json.replace(json.find(long_declared), long_declared.size(), declared);
  write_file(dir / "right.glb", glb(json, bytes));
  m = run_measured({"info", (dir / "right.glb").string()});
  EXPECT_EQ(m.status, 0) << m.err;
}

TEST(HostileInput, SparseGltfKeysCannotBecomeMillionsOfFrames) {
  const fs::path dir = temp_dir();
  write_file(dir / "long.gltf", animated_gltf({0, 333000}, 2));
  Measured m = run_measured({"info", (dir / "long.gltf").string()});
  expect_clean_refusal(m, "long.gltf", "over the memory budget");
  EXPECT_TRUE(contains(m.err, "9990001 frames x")) << m.err;
  expect_proportionate(m, fs::file_size(dir / "long.gltf"), "glTF with keys at 0 and 333,000 s");
  // Fewer frames, asked for, fit.
  m = run_measured({"info", (dir / "long.gltf").string(), "--opt", "fps=0.001"});
  EXPECT_EQ(m.status, 0) << m.err;
}

TEST(HostileInput, ResampleRefusesRatesThatWouldExhaustMemoryOrOverflow) {
  const fs::path dir = temp_dir();
  Measured m = run_measured({"convert", sample("09_06.bvh").string(), "--filter", "resample:fps=100000", (dir / "x.bvh").string()});
  EXPECT_EQ(m.status, 2) << m.err;
  EXPECT_TRUE(contains(m.err, "needs ")) << m.err;
  EXPECT_TRUE(contains(m.err, "over the memory budget")) << m.err;
  expect_proportionate(m, fs::file_size(sample("09_06.bvh")), "resample:fps=100000");
  m = run_measured({"convert", sample("09_06.bvh").string(), "--filter", "resample:fps=100000,max-memory=200", (dir / "x.bvh").string()});
  EXPECT_EQ(m.status, 0) << "a budget raised by the user is honoured: " << m.err;
  fs::remove(dir / "x.bvh");
  for (const char* rate : {"10000000", "1e300", "inf", "nan", "-5", "0"}) {
    m = run_measured({"convert", sample("09_06.bvh").string(), "--filter", std::string("resample:fps=") + rate, (dir / "x.bvh").string()});
    EXPECT_EQ(m.status, 1) << rate << ": " << m.err;
    EXPECT_TRUE(contains(m.err, "fps")) << m.err;
  }
  EXPECT_FALSE(fs::exists(dir / "x.bvh"));
}

TEST(HostileInput, DevicesAreNoInputFiles) {
  const fs::path dir = temp_dir();
  fs::create_symlink("/dev/zero", dir / "zero.bvh");
  Measured m = run_measured({"info", (dir / "zero.bvh").string()});
  EXPECT_EQ(m.status, 2) << m.err;
  EXPECT_TRUE(contains(m.err, "zero.bvh: is a device, not a file")) << m.err;
  EXPECT_LT(m.seconds, 5);
  // A /proc file states size 0 and may not end.
  m = run_measured({"info", "/proc/self/pagemap", "--from", "bvh"});
  expect_clean_refusal(m, "/proc/self/pagemap", "stopped reading after 16 MB");
  expect_proportionate(m, 0, "/proc/self/pagemap");
  // Standard input is read with '-'.
  m = run_measured({"info", "-", "--from", "bvh"}, sample("09_06.bvh").string());
  EXPECT_EQ(m.status, 0) << m.err;
  EXPECT_TRUE(contains(m.out, "frames")) << m.out;
}

// ---- careful writes -------------------------------------------------------------------------

TEST(CarefulWrites, SymlinksAreWrittenThroughAndStayLinks) {
  const fs::path dir = temp_dir();
  write_file(dir / "real.bvh", "old");
  ::chmod((dir / "real.bvh").c_str(), 0600);
  fs::create_symlink("real.bvh", dir / "link.bvh");
  Measured m = run_measured({"convert", sample("09_06.bvh").string(), (dir / "link.bvh").string()});
  ASSERT_EQ(m.status, 0) << m.err;
  EXPECT_TRUE(fs::is_symlink(dir / "link.bvh"));
  EXPECT_TRUE(contains(read_file(dir / "real.bvh"), "HIERARCHY"));
  struct stat st {};
  ::stat((dir / "real.bvh").c_str(), &st);
  EXPECT_EQ(st.st_mode & 0777, 0600u) << "the replaced file's permissions are kept";
  // A dangling link creates its target.
  fs::create_symlink("new.bvh", dir / "dangling.bvh");
  m = run_measured({"convert", sample("09_06.bvh").string(), (dir / "dangling.bvh").string()});
  ASSERT_EQ(m.status, 0) << m.err;
  EXPECT_TRUE(fs::is_symlink(dir / "dangling.bvh"));
  EXPECT_TRUE(contains(read_file(dir / "new.bvh"), "HIERARCHY"));
}

TEST(CarefulWrites, StandardOutputFifosAndDevicesAreWrittenDirectly) {
  const fs::path dir = temp_dir();
  Measured m = run_measured({"convert", sample("09_06.bvh").string(), "--to", "bvh", "-"});
  ASSERT_EQ(m.status, 0) << m.err;
  EXPECT_EQ(m.out.rfind("HIERARCHY", 0), 0u);
  m = run_measured({"convert", sample("09_06.bvh").string(), "--to", "bvh", "/dev/stdout"});
  ASSERT_EQ(m.status, 0) << m.err;
  EXPECT_EQ(m.out.rfind("HIERARCHY", 0), 0u);
  EXPECT_TRUE(fs::is_symlink("/dev/stdout")) << "/dev/stdout must stay what it was";
  // Through a shell's >>, /dev/stdout appends: it is the stream the caller opened.
  write_file(dir / "log.txt", "KEEP\n");
  auto appended = test::run_command("(" + test::quote(MTK_BINARY) + " convert " + test::quote(sample("09_06.bvh").string()) +
                                    " --to bvh /dev/stdout >> " + test::quote((dir / "log.txt").string()) + ")");
  EXPECT_EQ(appended.status, 0) << appended.err;
  EXPECT_EQ(read_file(dir / "log.txt").rfind("KEEP\nHIERARCHY", 0), 0u);
  // A FIFO: its reader gets the file, and it stays a FIFO.
  ASSERT_EQ(::mkfifo((dir / "pipe.bvh").c_str(), 0600), 0);
  std::string received;
  std::thread reader([&] { received = read_file(dir / "pipe.bvh"); });
  m = run_measured({"convert", sample("09_06.bvh").string(), (dir / "pipe.bvh").string()});
  reader.join();
  EXPECT_EQ(m.status, 0) << m.err;
  EXPECT_EQ(received.rfind("HIERARCHY", 0), 0u);
  struct stat st {};
  ::lstat((dir / "pipe.bvh").c_str(), &st);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
  // A full device says why.
  m = run_measured({"convert", sample("09_06.bvh").string(), "--to", "bvh", "/dev/full"});
  EXPECT_EQ(m.status, 2);
  EXPECT_TRUE(contains(m.err, "/dev/full: cannot write: No space left on device")) << m.err;
  // Standard output holds one file: CSV's hierarchy table cannot go there.
  m = run_measured({"convert", sample("09_06.bvh").string(), "--to", "csv", "-"});
  EXPECT_EQ(m.status, 1) << m.err;
  EXPECT_TRUE(contains(m.err, "standard output holds only one")) << m.err;
  EXPECT_TRUE(m.out.empty()) << "nothing partial on standard output";
  m = run_measured({"convert", sample("09_06.bvh").string(), "--to", "csv", "--opt", "hierarchy=false", "-"});
  EXPECT_EQ(m.status, 0) << m.err;
  EXPECT_EQ(m.out.rfind("time,", 0), 0u);
}

TEST(CarefulWrites, APlantedLinkAtEveryPossibleTemporaryNameIsNeverFollowed) {
  // Temporary names are random and created with O_EXCL: a link planted beside the target
  // under the old predictable name is left alone, and so is what it points at.
  const fs::path dir = temp_dir();
  write_file(dir / "victim.txt", "precious");
  for (int pid = 0; pid < 3; ++pid) fs::create_symlink(dir / "victim.txt", dir / (".o.bvh.mtk-" + std::to_string(pid) + "-0.tmp"));
  Measured m = run_measured({"convert", sample("09_06.bvh").string(), (dir / "o.bvh").string()});
  ASSERT_EQ(m.status, 0) << m.err;
  EXPECT_EQ(read_file(dir / "victim.txt"), "precious");
  int temporaries = 0;
  for (const auto& item : fs::directory_iterator(dir))
    temporaries += contains(item.path().filename().string(), ".mtk-") && !fs::is_symlink(item.path());
  EXPECT_EQ(temporaries, 0);
}

TEST(CarefulWrites, AnotherUsersLinkIsNotFollowed) {
  // In a shared folder (/tmp) a link another user planted at the output's name was
  // followed when root wrote, and a root-owned file was replaced.
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to plant a link of another user";
  const fs::path dir = temp_dir();
  ::chmod(dir.c_str(), 01777);
  write_file(dir / "precious.conf", "root's");
  fs::create_symlink(dir / "precious.conf", dir / "out.bvh");
  ASSERT_EQ(::lchown((dir / "out.bvh").c_str(), 65534, 65534), 0);
  Measured m = run_measured({"convert", sample("09_06.bvh").string(), (dir / "out.bvh").string()});
  EXPECT_EQ(m.status, 2) << m.err;
  EXPECT_TRUE(contains(m.err, "is a symbolic link of another user (uid 65534)")) << m.err;
  EXPECT_EQ(read_file(dir / "precious.conf"), "root's");
  // A link of one's own is followed, as before.
  fs::create_symlink(dir / "mine.bvh", dir / "own.bvh");
  m = run_measured({"convert", sample("09_06.bvh").string(), (dir / "own.bvh").string()});
  EXPECT_EQ(m.status, 0) << m.err;
  EXPECT_TRUE(fs::exists(dir / "mine.bvh"));
}

TEST(CarefulWrites, TemporariesAKilledRunLeftAreCleanedByTheNext) {
  const fs::path dir = temp_dir();
  // A process number no process has now.
  pid_t gone = 4000000;
  while (::kill(gone, 0) == 0 || errno != ESRCH) --gone;
  const std::string stale = ".g.bvh.mtk-" + std::to_string(gone) + "-abcdEFGH", legacy = ".g.bvh.mtk-ijklMNOP",
                    live = ".g.bvh.mtk-" + std::to_string(::getpid()) + "-qrstUVWX", other = ".notes.txt";
  for (const std::string& name : {stale, legacy, live, other}) {
    write_file(dir / name, "partial");
    const struct timespec old[2] = {{std::time(nullptr) - 3600, 0}, {std::time(nullptr) - 3600, 0}};
    ::utimensat(AT_FDCWD, (dir / name).c_str(), old, 0);
  }
  Measured m = run_measured({"convert", sample("09_06.bvh").string(), (dir / "g.bvh").string()});
  ASSERT_EQ(m.status, 0) << m.err;
  EXPECT_FALSE(fs::exists(dir / stale)) << "its process is gone";
  EXPECT_FALSE(fs::exists(dir / legacy)) << "mtk 0.1's naming, older than the run";
  EXPECT_TRUE(fs::exists(dir / live)) << "its process is alive";
  EXPECT_TRUE(fs::exists(dir / other)) << "not of mtk's naming";
}

TEST(CarefulWrites, AnInterruptedWriteLeavesNoTemporary) {
  const fs::path dir = temp_dir();
  const std::string plugins = std::string(MTK_TEST_PLUGIN_DIR) + "/hostile";
  for (int signal : {SIGTERM, SIGINT}) {
    const pid_t pid = fork();
    if (pid == 0) {
      int null = ::open("/dev/null", O_RDWR);
      dup2(null, 1), dup2(null, 2);
      execl(MTK_BINARY, MTK_BINARY, "--plugin-path", plugins.c_str(), "convert", sample("09_06.bvh").c_str(), (dir / "out.stall").c_str(),
            nullptr);
      _exit(127);
    }
    // Wait for the temporary to appear, then interrupt.
    bool appeared = false;
    for (int i = 0; i < 200 && !appeared; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      for (const auto& item : fs::directory_iterator(dir)) appeared = appeared || contains(item.path().filename().string(), ".mtk-");
    }
    EXPECT_TRUE(appeared);
    kill(pid, signal);
    int status = 0;
    waitpid(pid, &status, 0);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == signal) << "ends as the signal would";
    EXPECT_TRUE(fs::is_empty(dir)) << "temporary removed on signal " << signal;
  }
}

TEST(CarefulWrites, MultiFileOutputsChangeNothingWhenOneTargetIsBad) {
  const fs::path dir = temp_dir();
  write_file(dir / "w.csv", "old main");
  fs::create_directory(dir / "w_hierarchy.csv");
  Measured m = run_measured({"convert", sample("09_06.bvh").string(), (dir / "w.csv").string()});
  EXPECT_EQ(m.status, 1) << m.err;
  EXPECT_TRUE(contains(m.err, "w_hierarchy.csv: output is a directory")) << m.err;
  EXPECT_EQ(read_file(dir / "w.csv"), "old main");
  m = run_measured({"convert", sample("09_06.bvh").string(), dir.string() + "/w_hierarchy.csv"});
  EXPECT_EQ(m.status, 1) << m.err;
  // A rename that fails half way puts back what was replaced.
  fs::create_directory(dir / "side");
  write_file(dir / "main.txt", "old");
  {
    FileOutputSink sink(dir / "main.txt");
    sink.stream() << "new";
    sink.sibling(dir / "side" / "b.txt") << "side";
    sink.finish();
    fs::remove_all(dir / "side");  // the sibling's temporary goes with it
    Error e = test::error_of([&] { sink.commit(); });
    EXPECT_EQ(e.code(), ErrorCode::io);
  }
  EXPECT_EQ(read_file(dir / "main.txt"), "old");
  for (const auto& item : fs::directory_iterator(dir)) EXPECT_FALSE(contains(item.path().filename().string(), ".mtk-")) << item.path();
}

TEST(CarefulWrites, BatchInputsSharingAStemAreReportedNotOverwritten) {
  const fs::path in = temp_dir(), out = temp_dir() / "converted";
  fs::copy_file(sample("09_06.bvh"), in / "09_06.bvh");
  ASSERT_EQ(run_measured({"convert", sample("09_06.bvh").string(), (in / "09_06.exr").string()}).status, 0);
  fs::copy_file(sample("07_01.amc"), in / "07_01.amc");
  fs::copy_file(sample("07.asf"), in / "07.asf");
  Measured m = run_measured({"convert", in.string(), out.string(), "--to", "bvh"});
  EXPECT_EQ(m.status, 2) << m.err;
  EXPECT_TRUE(contains(m.err, "converted 1 of 3 files")) << m.err;
  EXPECT_TRUE(contains(m.err, "09_06.exr: would write")) << m.err;
  EXPECT_TRUE(contains(m.err, "09_06.bvh: would write")) << m.err;
  EXPECT_TRUE(fs::exists(out / "07_01.bvh"));
  EXPECT_FALSE(fs::exists(out / "09_06.bvh"));
  // A batch whose only file fails leaves no empty folders behind.
  const fs::path bad = temp_dir();
  fs::create_directories(bad / "deep" / "er");
  write_file(bad / "deep" / "er" / "bad.bvh", "HIERARCHY\n");
  m = run_measured({"convert", bad.string(), (bad.parent_path() / "fresh_out").string(), "--to", "bvh"});
  EXPECT_EQ(m.status, 2);
  EXPECT_FALSE(fs::exists(bad.parent_path() / "fresh_out")) << "no empty output folders";
}

TEST(CarefulWrites, ExportersRefuseWhatTheirFormatCannotHold) {
  const fs::path dir = temp_dir();
  std::string bvh = read_file(sample("09_06.bvh"));
  const std::size_t end_site = bvh.find("End Site");
  const std::size_t offset = bvh.find("OFFSET", end_site);
  bvh.replace(offset, bvh.find('\n', offset) - offset, "OFFSET 1e308 0 0");
  write_file(dir / "huge.bvh", bvh);
  for (const char* name : {"x.glb", "x.gltf", "x.exr", "x.csv", "x.bvh"}) {
    Measured m = run_measured({"convert", (dir / "huge.bvh").string(), (dir / name).string()});
    EXPECT_EQ(m.status, 2) << name << ": " << m.err;
    EXPECT_TRUE(contains(m.err, "end site is beyond 1e30")) << m.err;
    EXPECT_FALSE(fs::exists(dir / name));
  }
}

TEST(CarefulWrites, ThousandsOfGeneratedClipsDoNotExhaustFileDescriptors) {
  const fs::path dir = temp_dir();
  auto r = test::run_command("ulimit -n 48 && " + test::quote(MTK_BINARY) + " synth vrnn --count 200 --frames 4 -o " +
                             test::quote((dir / "g.bvh").string()));
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "g_199.bvh"));
}

// ---- smaller ----------------------------------------------------------------------------------

TEST(HostileInput, ExitStatusesFollowTheReadme) {
  const fs::path dir = temp_dir();
  fs::copy_file(sample("07_01.amc"), dir / "07_01.amc");
  EXPECT_EQ(run_measured({"info", (dir / "07_01.amc").string()}).status, 2) << "missing ASF";
  write_file(dir / "mystery.dat", "no format at all");
  EXPECT_EQ(run_measured({"info", (dir / "mystery.dat").string()}).status, 2) << "unrecognised format";
  Measured m = run_measured({"convert", sample("09_06.bvh").string(), dir.string()});
  EXPECT_EQ(m.status, 1) << "output is a directory: " << m.err;
  EXPECT_TRUE(contains(m.err, "output is a directory")) << m.err;
  m = run_measured({"synth", "vrnn", "--seed", "-3", "-o", (dir / "s.bvh").string()});
  EXPECT_EQ(m.status, 1) << "negative seeds are refused: " << m.err;
}

TEST(HostileInput, ControlCharactersInNamesAndContentsAreEscaped) {
  const fs::path dir = temp_dir();
  const std::string name = "evil\x1b[31mred.bvh";
  write_file(dir / name, "HIERARCHY\nROOT \x1b]0;owned\x07\n");
  Measured m = run_measured({"info", (dir / name).string()});
  EXPECT_EQ(m.status, 2);
  EXPECT_FALSE(contains(m.err, "\x1b")) << "no raw escape reaches the terminal";
  EXPECT_TRUE(contains(m.err, "evil\\x1b[31mred.bvh")) << m.err;
}

TEST(HostileInput, InfoShowsNamesEscapedAndItsJsonIsValidUtf8) {
  // mtk info printed raw ESC and BEL from joint names on its channels line, and its JSON
  // carried a file name's \xff\xfe bytes as they were.
  const fs::path dir = temp_dir();
  std::string bvh = read_file(sample("09_06.bvh"));
  const std::size_t root = bvh.find("ROOT ") + 5;
  bvh.replace(root, bvh.find('\n', root) - root, "hip\x1b]0;owned\x07");
  const std::string name = "\xff\xfe name.bvh";
  write_file(dir / name, bvh);
  Measured m = run_measured({"info", (dir / name).string()});
  ASSERT_EQ(m.status, 0) << m.err;
  EXPECT_FALSE(contains(m.out, "\x1b")) << "no raw escape reaches the terminal";
  EXPECT_FALSE(contains(m.out, "\x07"));
  EXPECT_TRUE(contains(m.out, "hip\\x1b]0;owned\\x07")) << m.out;
  m = run_measured({"info", "--json", "--joints", (dir / name).string()});
  ASSERT_EQ(m.status, 0) << m.err;
  EXPECT_EQ(valid_utf8(m.out), m.out) << "the JSON is UTF-8";
  EXPECT_TRUE(contains(m.out, "\\u001b]0;owned\\u0007")) << m.out;
  EXPECT_TRUE(contains(m.out, "\xef\xbf\xbd\xef\xbf\xbd name.bvh")) << "undecodable bytes become U+FFFD";
}

TEST(HostileInput, ByteOrderMarksAreAccepted) {
  const fs::path dir = temp_dir();
  const std::string bom = "\xEF\xBB\xBF";
  write_file(dir / "bom.bvh", bom + read_file(sample("09_06.bvh")));
  write_file(dir / "07.asf", bom + read_file(sample("07.asf")));
  write_file(dir / "07_01.amc", bom + read_file(sample("07_01.amc")));
  EXPECT_EQ(test::import_path(dir / "bom.bvh").motion.frame_count(), test::import_path(sample("09_06.bvh")).motion.frame_count());
  EXPECT_EQ(test::import_path(dir / "07_01.amc").motion.frame_count(), test::import_path(sample("07_01.amc")).motion.frame_count());
  Measured m = run_measured({"info", "-"}, (dir / "bom.bvh").string());
  EXPECT_EQ(m.status, 0) << "recognised by content, mark and all: " << m.err;
}

TEST(CarefulWrites, AFullDiskSaysSoAndKeepsTheOldFile) {
  const fs::path dir = temp_dir() / "small";
  fs::create_directory(dir);
  if (::geteuid() != 0 || std::system(("mount -t tmpfs -o size=128k tmpfs " + test::quote(dir.string()) + " 2>/dev/null").c_str()) != 0)
    GTEST_SKIP() << "needs root to mount a small tmpfs";
  write_file(dir / "walk.bvh", "old");
  for (const char* name : {"walk.bvh", "walk.csv"}) {
    Measured m = run_measured({"convert", sample("01_01.amc").string(), (dir / name).string()});
    EXPECT_EQ(m.status, 2) << m.err;
    EXPECT_TRUE(contains(m.err, std::string(name) + ": cannot write: No space left on device")) << m.err;
  }
  EXPECT_EQ(read_file(dir / "walk.bvh"), "old");
  EXPECT_FALSE(fs::exists(dir / "walk.csv"));
  int left = 0;
  for (const auto& item : fs::directory_iterator(dir)) left += item.path().filename() != "walk.bvh";
  EXPECT_EQ(left, 0) << "no temporaries left";
  std::system(("umount " + test::quote(dir.string())).c_str());
}

TEST(CarefulWrites, AFailedSynthOnAFullDiskLeavesNoFolderBehind) {
  const fs::path dir = temp_dir() / "full";
  fs::create_directory(dir);
  if (::geteuid() != 0 || std::system(("mount -t tmpfs -o size=1m tmpfs " + test::quote(dir.string()) + " 2>/dev/null").c_str()) != 0)
    GTEST_SKIP() << "needs root to mount a small tmpfs";
  Measured m = run_measured({"synth", "vrnn", "--count", "30", "--frames", "256", "-o", (dir / "gen" / "g.bvh").string()});
  EXPECT_EQ(m.status, 2) << m.err;
  EXPECT_TRUE(contains(m.err, "No space left on device")) << m.err;
  EXPECT_FALSE(fs::exists(dir / "gen")) << "the folder it made goes with its files";
  std::system(("umount " + test::quote(dir.string())).c_str());
}

TEST(HostileInput, SynthStreamsItsClipsAndChecksItsBudgetFirst) {
  // --count 100000 --frames 16 held every clip (90 KB each) to the end: 3.9 GB; --frames
  // 10000000 grew past 2.7 GB before failing.
  const fs::path dir = temp_dir();
#ifndef MTK_UNDER_ASAN
  const int few_clips = 4000, many_clips = 12000;
#else  // the sanitizers' memory is not mtk's, and 16,000 clips take minutes under them
  const int few_clips = 300, many_clips = 900;
#endif
  Measured few =
      run_measured({"-q", "synth", "vrnn", "--count", std::to_string(few_clips), "--frames", "16", "-o", (dir / "a" / "g.bvh").string()});
  ASSERT_EQ(few.status, 0) << few.err;
  Measured many =
      run_measured({"-q", "synth", "vrnn", "--count", std::to_string(many_clips), "--frames", "16", "-o", (dir / "b" / "g.bvh").string()});
  ASSERT_EQ(many.status, 0) << many.err;
  char last[32];
  std::snprintf(last, sizeof last, "g_%03d.bvh", many_clips - 1);
  EXPECT_TRUE(fs::exists(dir / "b" / last));
#ifndef MTK_UNDER_ASAN
  // 8,000 clips more cost what 8,000 files waiting for their rename do, not their clips.
  EXPECT_LT(many.peak_mb - few.peak_mb, 100) << few.peak_mb << " MB for 4000 clips, " << many.peak_mb << " MB for 12000";
#endif
  std::printf("[ synth ] %d x 16 frames: %.0f MB peak, %d: %.0f MB\n", few_clips, few.peak_mb, many_clips, many.peak_mb);
  Measured long_one = run_measured({"synth", "vrnn", "--frames", "10000000", "-o", (dir / "long.bvh").string()});
  EXPECT_EQ(long_one.status, 1) << long_one.err;
  EXPECT_TRUE(contains(long_one.err, "over the memory budget of 2048 MB; raise it with --max-memory MB")) << long_one.err;
  EXPECT_LT(long_one.peak_mb, 100);
  EXPECT_FALSE(fs::exists(dir / "long.bvh"));
  // Seeds are read exactly: 2^64 is no seed (it was taken as 2^64-1).
  for (const char* seed : {"18446744073709551616", "-1", "1e3", ""}) {
    Measured m = run_measured({"synth", "vrnn", "--seed", seed, "--frames", "4", "-o", (dir / "s.bvh").string()});
    EXPECT_EQ(m.status, 1) << seed << ": " << m.err;
  }
  EXPECT_EQ(run_measured({"synth", "vrnn", "--seed", "18446744073709551615", "--frames", "4", "-o", (dir / "s.bvh").string()}).status, 0);
}

TEST(CarefulWrites, OutputNamesNearTheNameLimitWork) {
  const fs::path dir = temp_dir();
  const std::string name = std::string(250, 'n') + ".bvh";  // 254 bytes
  Measured m = run_measured({"convert", sample("09_06.bvh").string(), (dir / name).string()});
  EXPECT_EQ(m.status, 0) << m.err;
  EXPECT_TRUE(fs::exists(dir / name));
}

TEST(HostileInput, SmallerParserHoles) {
  // A second :root.
  std::string asf = read_file(sample("07.asf"));
  const std::size_t root = asf.find(":root");
  const std::size_t bonedata = asf.find(":bonedata");
  std::string twice = asf.substr(0, bonedata) + asf.substr(root, bonedata - root) + asf.substr(bonedata);
  Error e = test::error_of([&] { test::import_text(twice, "07.asf"); });
  EXPECT_NE(e.message().find("second :root section"), std::string::npos) << e.what();
  // Frame numbers near the integer limit.
  const fs::path dir = temp_dir();
  fs::copy_file(sample("07.asf"), dir / "07.asf");
  std::string amc = read_file(sample("07_01.amc"));
  const std::size_t first = amc.find("\n1\n");
  write_file(dir / "07_02.amc", amc.substr(0, first) + "\n9223372036854775807\n" + amc.substr(first + 3));
  e = test::error_of([&] { test::import_path(dir / "07_02.amc"); });
  EXPECT_EQ(e.code(), ErrorCode::bad_input);
  EXPECT_NE(e.message().find("out of range"), std::string::npos) << e.what();
  // A CUBICSPLINE sampler needs three outputs per key; a wrong count is refused, not
  // read as something else.
  write_file(dir / "spline.gltf", animated_gltf({0, 1, 2}, 3, "CUBICSPLINE"));
  e = test::error_of([&] { test::import_path(dir / "spline.gltf"); });
  EXPECT_EQ(e.code(), ErrorCode::bad_input);
  EXPECT_NE(e.message().find("CUBICSPLINE"), std::string::npos) << e.what();
  write_file(dir / "spline_ok.gltf", animated_gltf({0, 1, 2}, 9, "CUBICSPLINE"));
  EXPECT_GT(test::import_path(dir / "spline_ok.gltf").motion.frame_count(), 1);
}

}  // namespace
}  // namespace mtk
