#include "assimp_reader.hpp"
#include "gltf_checks.hpp"
#include "structure_checks.hpp"

#include <mtk/detail/clip_bytes.hpp>
#include <mtk/detail/isolated.hpp>
#include <mtk/detail/nesting.hpp>
#include <mtk/error.hpp>
#include <mtk/fk.hpp>
#include <mtk/units.hpp>

#include <assimp/BaseImporter.h>
#include <assimp/DefaultIOSystem.h>
#include <assimp/MemoryIOWrapper.h>
#include <assimp/config.h>
#include <assimp/importerdesc.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include <Eigen/SVD>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <map>
#include <set>

namespace mtk::assimp {
namespace {

using Mat4 = Eigen::Matrix4d;

Mat4 to_eigen(const aiMatrix4x4& m) {
  Mat4 out;
  out << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3, m.d4;
  return out;
}

Vec3 to_eigen(const aiVector3D& v) { return Vec3(v.x, v.y, v.z); }
Quat to_eigen(const aiQuaternion& q) { return Quat(q.w, q.x, q.y, q.z).normalized(); }

// A rigid transform with uniform scale: what mtk's joints can express.
struct Similarity {
  Quat rotation = Quat::Identity();
  Vec3 translation = Vec3::Zero();
  double scale = 1.0;
  double anisotropy = 0.0;  // relative spread of the scale factors (0: uniform)
};

Similarity decompose(const Mat4& m) {
  Similarity out;
  out.translation = m.block<3, 1>(0, 3);
  Eigen::JacobiSVD<Mat3> svd(m.block<3, 3>(0, 0), Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 r = svd.matrixU() * svd.matrixV().transpose();
  Vec3 s = svd.singularValues();
  if (r.determinant() < 0) {  // a mirroring transform: keep a proper rotation, flip one scale
    Mat3 u = svd.matrixU();
    u.col(2) = -u.col(2);
    r = u * svd.matrixV().transpose();
    s[2] = -s[2];
  }
  out.rotation = Quat(r).normalized();
  out.scale = s.mean();
  out.anisotropy = out.scale != 0 ? (s.maxCoeff() - s.minCoeff()) / std::abs(out.scale) : 0.0;
  return out;
}

// Keys of one channel sampled at increasing times.
template <class Key, class Value, class Blend>
class Track {
 public:
  Track(const Key* keys, unsigned count, Blend blend) : keys_(keys), count_(count), blend_(blend) {}
  bool empty() const { return count_ == 0; }
  Value at(double time) {
    if (time <= keys_[0].mTime) return convert(keys_[0].mValue);
    while (cursor_ + 1 < count_ && keys_[cursor_ + 1].mTime <= time) ++cursor_;
    if (cursor_ + 1 >= count_) return convert(keys_[count_ - 1].mValue);
    const Key& a = keys_[cursor_];
    const Key& b = keys_[cursor_ + 1];
    const double span = b.mTime - a.mTime;
    const double t = span > 0 ? (time - a.mTime) / span : 0.0;
    return blend_(convert(a.mValue), convert(b.mValue), t);
  }

 private:
  static Value convert(const decltype(Key::mValue)& v) { return to_eigen(v); }
  const Key* keys_;
  unsigned count_;
  unsigned cursor_ = 0;
  Blend blend_;
};

auto lerp = [](const Vec3& a, const Vec3& b, double t) -> Vec3 { return a + t * (b - a); };
auto slerp = [](const Quat& a, const Quat& b, double t) -> Quat { return a.slerp(t, b).normalized(); };

bool is_ancestor(const aiNode* ancestor, const aiNode* node) {
  for (; node; node = node->mParent)
    if (node == ancestor) return true;
  return false;
}

const aiAnimation& choose_animation(const aiScene& scene, const std::string& wanted, const std::string& file, Diagnostics& diagnostics) {
  const unsigned count = scene.mNumAnimations;
  std::string names;
  for (unsigned a = 0; a < count; ++a) names += (a ? ", " : "") + std::to_string(a) + " '" + scene.mAnimations[a]->mName.C_Str() + "'";
  const aiAnimation* chosen = nullptr;
  for (unsigned a = 0; a < count && !chosen; ++a)
    if (wanted == scene.mAnimations[a]->mName.C_Str()) chosen = scene.mAnimations[a];
  if (!chosen) {
    char* end = nullptr;
    const long index = std::strtol(wanted.c_str(), &end, 10);
    if (!wanted.empty() && *end == '\0' && index >= 0 && static_cast<unsigned long>(index) < count) chosen = scene.mAnimations[index];
  }
  if (!chosen) throw Error(ErrorCode::usage, "no animation '" + wanted + "' in this file; it has " + names, SourceLocation{file});
  if (count > 1)
    diagnostics.note(file + ": " + std::to_string(count) + " animations (" + names + "); reading '" + chosen->mName.C_Str() +
                     "'; pick another with --opt animation=NAME|INDEX");
  return *chosen;
}

// Every key time of the channels, in ticks, sorted, each once.
std::vector<double> key_times(const std::map<const aiNode*, const aiNodeAnim*>& channels) {
  std::vector<double> times;
  for (const auto& [node, ch] : channels) {
    for (unsigned k = 0; k < ch->mNumPositionKeys; ++k) times.push_back(ch->mPositionKeys[k].mTime);
    for (unsigned k = 0; k < ch->mNumRotationKeys; ++k) times.push_back(ch->mRotationKeys[k].mTime);
    for (unsigned k = 0; k < ch->mNumScalingKeys; ++k) times.push_back(ch->mScalingKeys[k].mTime);
  }
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  return times;
}

// The regular spacing of sorted key times, in ticks, when there is one.
std::optional<double> key_spacing(const std::vector<double>& times) {
  if (times.size() < 2) return std::nullopt;
  // Key times are often stored as floats: take the typical gap, then the exact step that
  // fits a whole number of them between the first and last key, and check every key
  // lies on that grid within 1% of a step.
  std::vector<double> gaps;
  for (std::size_t i = 1; i < times.size(); ++i) gaps.push_back(times[i] - times[i - 1]);
  std::nth_element(gaps.begin(), gaps.begin() + static_cast<std::ptrdiff_t>(gaps.size() / 2), gaps.end());
  const double typical = gaps[gaps.size() / 2];
  // Reduced curves (a key where the motion needs one) keep frames on the grid but skip
  // most: their typical gap is several frames, the shortest one frame.
  double shortest = typical;
  for (double g : gaps)
    if (g > 0) shortest = std::min(shortest, g);
  const double span = times.back() - times.front();
  for (const double gap : {typical, shortest}) {
    if (!(gap > 0)) continue;
    const double steps = std::round(span / gap);
    if (!(steps >= 1)) continue;
    const double step = span / steps;
    bool on_grid = true;
    for (double t : times) {
      const double n = (t - times.front()) / step;
      if (std::abs(n - std::round(n)) > 1e-2) {
        on_grid = false;
        break;
      }
    }
    if (on_grid) return step;
  }
  return std::nullopt;
}

double ticks_per_second(const aiAnimation& animation) {
  // Assimp leaves 0 when the format does not say; its own viewers then use 25.
  return animation.mTicksPerSecond > 0 ? animation.mTicksPerSecond : 25.0;
}

std::optional<double> scene_metadata_number(const aiScene& scene, const char* key) {
  if (!scene.mMetaData) return std::nullopt;
  int i = 0;
  double d = 0;
  float f = 0;
  if (scene.mMetaData->Get(key, i)) return static_cast<double>(i);
  if (scene.mMetaData->Get(key, d)) return d;
  if (scene.mMetaData->Get(key, f)) return static_cast<double>(f);
  return std::nullopt;
}

std::string format_name(const Assimp::Importer& importer, const std::string& extension) {
  const int index = importer.GetImporterIndex(extension.c_str());
  const aiImporterDesc* desc = index >= 0 ? importer.GetImporterInfo(static_cast<std::size_t>(index)) : nullptr;
  return desc ? desc->mName : extension;
}

// True when every key of the channel equals the node's rest transform.
bool is_static(const aiNodeAnim& channel, const aiMatrix4x4& rest_matrix) {
  const Similarity rest = decompose(to_eigen(rest_matrix));
  const double length = std::max(1e-9, rest.translation.norm());
  for (unsigned k = 0; k < channel.mNumPositionKeys; ++k)
    if ((to_eigen(channel.mPositionKeys[k].mValue) - rest.translation).norm() > 1e-6 * length) return false;
  for (unsigned k = 0; k < channel.mNumRotationKeys; ++k)
    if (rotation_distance(to_eigen(channel.mRotationKeys[k].mValue), rest.rotation) > 1e-6) return false;
  for (unsigned k = 0; k < channel.mNumScalingKeys; ++k)
    if (std::abs(channel.mScalingKeys[k].mValue.x - rest.scale) > 1e-6 * std::abs(rest.scale)) return false;
  return true;
}

// A binary glTF's container is checked here: Assimp reads past a wrong declared length
// or a short chunk, and a file cut short must not pass as a shorter animation.
void check_glb_container(std::string_view bytes, const std::string& file) {
  if (bytes.size() < 4 || bytes.substr(0, 4) != "glTF") return;
  auto u32 = [&](std::size_t at) {
    std::uint32_t v = 0;
    std::memcpy(&v, bytes.data() + at, 4);
    return static_cast<std::size_t>(v);
  };
  auto fail = [&](const std::string& why) { throw Error(ErrorCode::bad_input, "broken .glb container: " + why, SourceLocation{file}); };
  if (bytes.size() < 20) fail("the file ends inside its 12-byte header");
  if (u32(4) != 2) fail("version " + std::to_string(u32(4)) + ", expected 2");
  if (u32(8) != bytes.size())
    fail("the header declares " + std::to_string(u32(8)) + " bytes, the file has " + std::to_string(bytes.size()) + " (truncated?)");
  for (std::size_t at = 12; at < bytes.size();) {
    if (bytes.size() - at < 8) fail("a chunk header is cut at byte " + std::to_string(at));
    const std::size_t length = u32(at);
    if (length > bytes.size() - at - 8)
      fail("the chunk at byte " + std::to_string(at) + " declares " + std::to_string(length) + " bytes past the end of the file");
    at += 8 + length;
  }
}

// What Assimp's recursive parsers would see, measured first: a glTF's JSON and node
// hierarchy, FBX records, a COLLADA file's elements, the tokens of DirectX .x, B3D chunks,
// OpenGEX braces; and what declared sizes unpack to, against the memory budget.
GltfFacts check_structure(std::string_view bytes, const std::string& extension, const std::string& file, double budget_bytes) {
  const std::string raise = "--opt max_memory=MB";
  if (bytes.size() >= 4 && bytes.substr(0, 4) == "glTF") {
    check_glb_container(bytes, file);
    return check_gltf(bytes, file);
  }
  if (extension == "gltf" || extension == "glb") return check_gltf(bytes, file);
  if (extension == "fbx") check_fbx(bytes, file, budget_bytes, raise);
  if (extension == "x") check_x(bytes, file, budget_bytes, raise);
  if (extension == "b3d") check_b3d(bytes, file);
  if (extension == "ogex") check_opengex(bytes, file);
  if (extension == "dae") check_element_nesting(bytes, file);
  return {};
}

// Which other files a scene may read: regular files inside `root` (the input's folder
// unless the user widened it) and below, as many bytes as `budget_bytes` allows. A path in
// a file never decides where mtk reads beyond what the user named.
struct ReferencePolicy {
  std::optional<std::filesystem::path> root;  // canonical; none: the input came from memory or a pipe
  double budget_bytes = 0;
};

// A reference as the file spells it ("walk%201.bin") as a path ("walk 1.bin").
std::string percent_decoded(std::string_view uri) {
  std::string out;
  for (std::size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit(static_cast<unsigned char>(uri[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(uri[i + 2]))) {
      out += static_cast<char>(std::stoi(std::string(uri.substr(i + 1, 2)), nullptr, 16));
      i += 2;
    } else {
      out += uri[i];
    }
  }
  return out;
}

// The canonical path of `file` when `policy` lets it be read, else nullopt and, when it
// exists but is not allowed, why in `refusal`.
std::optional<std::filesystem::path> admitted(const std::string& file, const ReferencePolicy& policy, std::string& refusal) {
  namespace fs = std::filesystem;
  if (!policy.root) {
    refusal = "it refers to another file ('" + file + "'), and a file read from standard input or memory has no folder to read it from";
    return std::nullopt;
  }
  std::error_code ec;
  const fs::path canonical = fs::canonical(fs::path(file), ec);
  if (ec) return std::nullopt;  // missing: Assimp says so
  const fs::path relative = canonical.lexically_relative(*policy.root);
  if (relative.empty() || *relative.begin() == "..") {
    refusal = "it refers to '" + file + "', outside the folder its references may be read from (" + policy.root->string() +
              "); --opt external_root=DIR names another";
    return std::nullopt;
  }
  if (!fs::is_regular_file(canonical, ec)) {
    refusal = "it refers to '" + file + "', which is not a regular file";
    return std::nullopt;
  }
  return canonical;
}

// Gives Assimp the bytes mtk already read for the main file, NUL-padded (Assimp's format
// detection runs strlen over what it reads, one byte past a buffer that ends without a
// NUL), and the files beside it that the reference policy admits (a .gltf's .bin), read
// whole into memory: a FIFO or a device is never opened for Assimp, a file outside the
// folder never read. What was refused is kept, for the error after the read.
class SourceIOSystem : public Assimp::DefaultIOSystem {
 public:
  SourceIOSystem(std::string main_path, const std::string& padded, std::size_t size, ReferencePolicy policy)
      : main_(std::move(main_path)), padded_(padded), size_(size), policy_(std::move(policy)) {}
  bool Exists(const char* file) const override { return is_main(file) || (file && admitted(file, policy_, refusal_)); }
  Assimp::IOStream* Open(const char* file, const char* mode) override {
    if (is_main(file)) return new Assimp::MemoryIOStream(reinterpret_cast<const std::uint8_t*>(padded_.data()), size_, false);
    if (!file || (mode && std::strpbrk(mode, "wa+"))) return nullptr;  // Assimp's importers only read
    const auto path = admitted(file, policy_, refusal_);
    if (!path) return nullptr;
    const int fd = ::open(path->c_str(), O_RDONLY | O_NONBLOCK | O_NOFOLLOW | O_CLOEXEC);
    if (fd < 0) return nullptr;
    struct stat st {};
    std::uint8_t* data = nullptr;
    std::size_t got = 0;
    if (fstat(fd, &st) == 0 && S_ISREG(st.st_mode)) {
      const auto size = static_cast<std::size_t>(st.st_size);
      if (read_bytes_ + static_cast<double>(size) > policy_.budget_bytes) {
        refusal_ = "its references ('" + std::string(file) + "' and others) hold more than the memory budget of " +
                   std::to_string(static_cast<long long>(policy_.budget_bytes / 1e6)) + " MB; raise it with --opt max_memory=MB";
      } else {
        data = new std::uint8_t[size + 1];
        while (got < size) {
          const ssize_t n = ::read(fd, data + got, size - got);
          if (n < 0 && errno == EINTR) continue;
          if (n <= 0) break;
          got += static_cast<std::size_t>(n);
        }
        data[got] = 0;
        read_bytes_ += static_cast<double>(got);
      }
    } else {
      refusal_ = "it refers to '" + std::string(file) + "', which is not a regular file";
    }
    ::close(fd);
    if (!data) return nullptr;
    return new Assimp::MemoryIOStream(data, got, true);
  }
  void Close(Assimp::IOStream* stream) override { delete stream; }
  const std::string& refusal() const { return refusal_; }

 private:
  bool is_main(const char* file) const { return file && main_ == file; }
  std::string main_;
  const std::string& padded_;
  std::size_t size_;
  ReferencePolicy policy_;
  mutable std::string refusal_;
  double read_bytes_ = 0;
};

// True when some Assimp importer of this extension (glTF 1 and 2 share .gltf) recognises
// the content, or when no importer claims the extension at all (--from assimp).
bool claimed_by_its_importers(Assimp::Importer& importer, const std::string& extension, const std::string& path) {
  bool any = false;
  for (std::size_t i = 0; i < importer.GetImporterCount(); ++i) {
    const aiImporterDesc* desc = importer.GetImporterInfo(i);
    if (!desc || !desc->mFileExtensions) continue;
    std::string_view list = desc->mFileExtensions;  // "gltf glb"
    bool claims = false;
    for (std::size_t at = 0; at < list.size();) {
      std::size_t end = list.find(' ', at);
      if (end == std::string_view::npos) end = list.size();
      claims = claims || list.substr(at, end - at) == extension;
      at = end + 1;
    }
    if (!claims) continue;
    any = true;
    if (importer.GetImporter(i)->CanRead(path, importer.GetIOHandler(), true)) return true;
  }
  return !any;
}

}  // namespace

const std::vector<std::string>& animated_extensions() {
  // FBX has mtk's own importer; Assimp still reads it with --from assimp.
  static const std::vector<std::string> extensions{"dae", "gltf", "glb", "x", "md5mesh", "md5anim", "ms3d", "b3d", "smd", "ogex", "3ds"};
  return extensions;
}

namespace {

// Every channel's keys must come in time order: Track and the resampling assume it, and
// a file whose key times wrap (a malformed FBX KeyTime array) would otherwise read as
// other rotations without a word.
void check_key_order(const aiAnimation& animation, const std::string& file) {
  for (unsigned c = 0; c < animation.mNumChannels; ++c) {
    const aiNodeAnim& ch = *animation.mChannels[c];
    auto check = [&](const auto* keys, unsigned count, const char* what) {
      for (unsigned k = 1; k < count; ++k)
        if (!(keys[k].mTime >= keys[k - 1].mTime))
          throw Error(ErrorCode::bad_input,
                      std::string("the ") + what + " keys of '" + ch.mNodeName.C_Str() + "' go back in time at key " + std::to_string(k) +
                          " (" + std::to_string(keys[k - 1].mTime) + " then " + std::to_string(keys[k].mTime) + " ticks): broken key times",
                      SourceLocation{file});
    };
    check(ch.mPositionKeys, ch.mNumPositionKeys, "position");
    check(ch.mRotationKeys, ch.mNumRotationKeys, "rotation");
    check(ch.mScalingKeys, ch.mNumScalingKeys, "scale");
  }
}

Clip read_in_process(const InputSource& source, const ReadSettings& settings, const ReferencePolicy& policy, Diagnostics& diagnostics) {
  const std::string& file = source.name();
  const std::string_view bytes = source.bytes();
  std::string padded;
  padded.reserve(bytes.size() + 16);
  padded.assign(bytes).append(16, '\0');
  Assimp::Importer importer;
  // Pivots as separate "$AssimpFbx$" helper nodes would become joints; fold them in.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_FBX_PRESERVE_PIVOTS, false);
  // By path, so that files beside it are found; a memory source gets a name of its kind.
  const std::string extension = source.extension();
  const std::string path = source.path() ? source.path()->string() : "memory." + extension;
  auto* io = new SourceIOSystem(path, padded, bytes.size(), policy);
  importer.SetIOHandler(io);  // the importer owns it
  // The importer of the file's extension must recognise its content. Otherwise Assimp
  // tries every other importer on it, and some of those read past their own buffers
  // (fuzz_glb found one in 20 s): a file is read as what it claims to be, or refused.
  if (!claimed_by_its_importers(importer, extension, path))
    throw Error(ErrorCode::bad_input,
                "not a ." + extension + " file: Assimp's " + format_name(importer, extension) + " does not recognise its content",
                SourceLocation{file});
  const aiScene* scene = importer.ReadFile(path, 0);
  if (!io->refusal().empty()) throw Error(ErrorCode::bad_input, io->refusal(), SourceLocation{file});
  if (!scene || !scene->mRootNode) {
    std::string why = importer.GetErrorString();
    throw Error(ErrorCode::bad_input, "Assimp cannot read this file: " + (why.empty() ? std::string("unknown format") : why),
                SourceLocation{file});
  }
  if (scene->mNumAnimations == 0)
    throw Error(ErrorCode::bad_input,
                "no animation in this file (" + std::to_string(scene->mNumMeshes) + " meshes, " + std::to_string(scene->mNumAnimations) +
                    " animations): mtk reads animated skeletons",
                SourceLocation{file});
  const aiAnimation& animation = choose_animation(*scene, settings.animation, file, diagnostics);
  check_key_order(animation, file);

  // The nodes that matter: every node the animation drives, and every mesh bone.
  std::map<const aiNode*, const aiNodeAnim*> channel_of;
  std::set<const aiNode*> marked;
  for (unsigned c = 0; c < animation.mNumChannels; ++c) {
    const aiNodeAnim* channel = animation.mChannels[c];
    const aiNode* node = scene->mRootNode->FindNode(channel->mNodeName);
    if (!node) {
      diagnostics.warning(file + ": animation channel for '" + channel->mNodeName.C_Str() + "', which is no node of the scene; ignored");
      continue;
    }
    if (channel->mNumPositionKeys + channel->mNumRotationKeys + channel->mNumScalingKeys == 0) continue;
    channel_of[node] = channel;
    marked.insert(node);
  }
  if (channel_of.empty())
    throw Error(ErrorCode::bad_input, std::string("animation '") + animation.mName.C_Str() + "' has no keys on any node of the scene",
                SourceLocation{file});
  for (unsigned m = 0; m < scene->mNumMeshes; ++m)
    for (unsigned b = 0; b < scene->mMeshes[m]->mNumBones; ++b)
      if (const aiNode* node = scene->mRootNode->FindNode(scene->mMeshes[m]->mBones[b]->mName)) marked.insert(node);
  // A childless node that never moves from its rest transform under a marked parent is a
  // bone tip (BVH End Sites, which Assimp makes nodes and bones of a stand-in mesh): it
  // becomes its parent's end site, not a joint.
  for (auto it = marked.begin(); it != marked.end();) {
    const aiNode* node = *it;
    auto channel = channel_of.find(node);
    const bool tip = node->mNumChildren == 0 && node->mNumMeshes == 0 && node->mParent && marked.count(node->mParent) &&
                     (channel == channel_of.end() || is_static(*channel->second, node->mTransformation));
    if (tip) {
      if (channel != channel_of.end()) channel_of.erase(channel);
      it = marked.erase(it);
    } else {
      ++it;
    }
  }
  if (channel_of.empty())
    throw Error(ErrorCode::bad_input, std::string("animation '") + animation.mName.C_Str() + "' moves no node of the scene",
                SourceLocation{file});

  // Their lowest common ancestor is the root joint.
  const aiNode* root = *marked.begin();
  for (const aiNode* node : marked)
    while (!is_ancestor(root, node)) root = root->mParent;

  // Joints: the root and every node on a path from it to a marked node, parents first.
  std::set<const aiNode*> needed;
  for (const aiNode* node : marked)
    for (const aiNode* n = node; n && n != root->mParent; n = n->mParent) needed.insert(n);
  std::vector<const aiNode*> nodes;
  std::vector<int> parents;
  std::vector<std::pair<const aiNode*, int>> stack{{root, -1}};
  while (!stack.empty()) {
    auto [node, parent] = stack.back();
    stack.pop_back();
    const int index = static_cast<int>(nodes.size());
    nodes.push_back(node);
    parents.push_back(parent);
    for (unsigned c = node->mNumChildren; c-- > 0;)
      if (needed.count(node->mChildren[c])) stack.emplace_back(node->mChildren[c], index);
  }

  // Everything above the root joint is folded into it.
  Mat4 above = Mat4::Identity();
  for (const aiNode* n = root->mParent; n; n = n->mParent) above = to_eigen(n->mTransformation) * above;
  const Similarity base = decompose(above);

  Clip clip;
  Skeleton& skeleton = clip.skeleton;
  const int joint_count = static_cast<int>(nodes.size());
  std::vector<Similarity> rest(static_cast<std::size_t>(joint_count));
  std::vector<double> inherited_scale(static_cast<std::size_t>(joint_count));  // scale applied to a joint's own translation
  std::set<std::string> used_names;
  bool warned_anisotropy = base.anisotropy > 1e-4;
  if (warned_anisotropy) diagnostics.warning(file + ": non-uniform scale above the skeleton; mtk keeps its mean");
  for (int j = 0; j < joint_count; ++j) {
    const aiNode* node = nodes[static_cast<std::size_t>(j)];
    Similarity local = decompose(to_eigen(node->mTransformation));
    if (local.anisotropy > 1e-4 && !warned_anisotropy) {
      diagnostics.warning(file + ": non-uniform scale on node '" + node->mName.C_Str() + "'; mtk keeps its mean");
      warned_anisotropy = true;
    }
    const int parent = parents[static_cast<std::size_t>(j)];
    const double scale_above =
        parent < 0 ? base.scale : inherited_scale[static_cast<std::size_t>(parent)] * rest[static_cast<std::size_t>(parent)].scale;
    inherited_scale[static_cast<std::size_t>(j)] = scale_above;
    rest[static_cast<std::size_t>(j)] = local;

    Joint joint;
    std::string name = node->mName.C_Str();
    if (name.empty()) name = "joint" + std::to_string(j);
    std::string unique = name;
    for (int k = 2; used_names.count(unique); ++k) unique = name + "_" + std::to_string(k);
    used_names.insert(unique);
    joint.name = unique;
    joint.parent = parent;
    joint.offset =
        parent < 0 ? Vec3(base.translation + base.scale * (base.rotation * local.translation)) : Vec3(scale_above * local.translation);
    joint.channels = {Channel::rz, Channel::rx, Channel::ry};
    joint.composition = RotationComposition::first_outermost;
    // A leaf joint's first child that is not a joint (a Blender "_end" tip) marks where
    // its bone ends.
    bool leaf = true;
    for (unsigned c = 0; c < node->mNumChildren; ++c) leaf = leaf && !needed.count(node->mChildren[c]);
    if (leaf && node->mNumChildren > 0 && node->mChildren[0]->mNumMeshes == 0) {
      Similarity tip = decompose(to_eigen(node->mChildren[0]->mTransformation));
      joint.end_site = scale_above * local.scale * tip.translation;
    }
    skeleton.joints.push_back(std::move(joint));
  }

  // Frames: the source's key spacing when regular, else the requested or default rate.
  const std::vector<double> times = key_times(channel_of);  // not empty: every kept channel has keys
  const double first = times.front(), last = times.back();
  const double tps = ticks_per_second(animation);
  double fps = 30.0;
  double frame_ticks = 0;  // ticks from one frame to the next
  double frame_estimate = 0;
  if (settings.fps) {
    fps = *settings.fps;
  } else if (auto step = key_spacing(times); step && tps / *step >= 1.0 && tps / *step <= 1000.0) {
    // Frames sit exactly on the keys; the rate is reported rounded when it is within
    // 0.1% of a whole number (BVH's "Frame Time: 0.008333" is 120 fps).
    frame_ticks = *step;
    frame_estimate = std::round((last - first) / *step) + 1;
    fps = tps / *step;
    if (source.extension() == "bvh") {
      // Assimp keeps a BVH's "Frame Time" as a float: its shortest decimal is what the file
      // wrote, so the rate is the one mtk's own BVH importer reads from the same text.
      const std::string written = shortest_float_text(static_cast<float>(*step / tps));
      double frame_time = 0;
      std::from_chars(written.data(), written.data() + written.size(), frame_time);
      if (frame_time > 0) fps = frame_rate_from_frame_time(frame_time, decimals_written(written));
    } else if (std::abs(fps - std::round(fps)) < 1e-3 * fps) {
      fps = std::round(fps);  // key times stored as floats land a hair off whole rates
    }
  } else {
    diagnostics.note(file + ": keys are not evenly spaced; resampled at 30 fps (choose with --opt fps=N)");
  }
  if (frame_ticks == 0) {
    frame_ticks = tps / fps;
    // Key times stored as floats land a hair before the last frame: allow 1% of a frame.
    frame_estimate = std::floor((last - first) / frame_ticks + 1e-2) + 1;
  }
  if (!(frame_estimate >= 1) || frame_estimate > 1e7)
    throw Error(ErrorCode::bad_input, "animation spans " + std::to_string((last - first) / tps) + " s, which is no usable length",
                SourceLocation{file});
  check_motion_budget(frame_estimate, joint_count, joint_count, motion_budget_bytes(settings.max_memory_mb, bytes.size()), file,
                      "--opt max_memory=MB (or --opt fps=N for fewer frames)");
  const int frames = static_cast<int>(frame_estimate);

  // Joints whose translation moves get a track; the root always does when it has keys.
  std::vector<int> translated;
  for (int j = 0; j < joint_count; ++j) {
    auto it = channel_of.find(nodes[static_cast<std::size_t>(j)]);
    if (it == channel_of.end() || it->second->mNumPositionKeys == 0) continue;
    const aiNodeAnim& ch = *it->second;
    bool moves = j == 0;
    const Vec3 r = rest[static_cast<std::size_t>(j)].translation;
    const double tolerance = 1e-6 * std::max(1.0, r.norm());
    for (unsigned k = 0; k < ch.mNumPositionKeys && !moves; ++k) moves = (to_eigen(ch.mPositionKeys[k].mValue) - r).norm() > tolerance;
    if (moves) translated.push_back(j);
  }
  for (int j : translated) skeleton[j].channels.insert(skeleton[j].channels.begin(), {Channel::tx, Channel::ty, Channel::tz});

  Motion& motion = clip.motion;
  motion = Motion(frames, joint_count, fps, translated);
  bool warned_scale_keys = false;
  for (int j = 0; j < joint_count; ++j) {
    const Similarity& r = rest[static_cast<std::size_t>(j)];
    auto it = channel_of.find(nodes[static_cast<std::size_t>(j)]);
    const aiNodeAnim* ch = it == channel_of.end() ? nullptr : it->second;
    if (ch && ch->mNumScalingKeys > 0 && !warned_scale_keys) {
      for (unsigned k = 0; k < ch->mNumScalingKeys; ++k) {
        const aiVector3D& s = ch->mScalingKeys[k].mValue;
        if (std::abs(s.x - r.scale) + std::abs(s.y - r.scale) + std::abs(s.z - r.scale) > 1e-4 * 3 * std::abs(r.scale)) {
          diagnostics.warning(file + ": scale keys on '" + nodes[static_cast<std::size_t>(j)]->mName.C_Str() +
                              "' (and maybe others) ignored: mtk joints do not scale");
          warned_scale_keys = true;
          break;
        }
      }
    }
    Track<aiQuatKey, Quat, decltype(slerp)> rotations(ch ? ch->mRotationKeys : nullptr, ch ? ch->mNumRotationKeys : 0, slerp);
    Track<aiVectorKey, Vec3, decltype(lerp)> positions(ch ? ch->mPositionKeys : nullptr, ch ? ch->mNumPositionKeys : 0, lerp);
    const int track = motion.track_of(j);
    const double scale_above = inherited_scale[static_cast<std::size_t>(j)];
    for (int f = 0; f < frames; ++f) {
      const double time = first + f * frame_ticks;
      Quat q = rotations.empty() ? r.rotation : rotations.at(time);
      if (j == 0) q = base.rotation * q;
      motion.rotation(f, j) = q.normalized();
      if (track >= 0) {
        const Vec3 t = positions.at(time);
        motion.translation(f, track) = j == 0 ? Vec3(base.translation + base.scale * (base.rotation * t)) : Vec3(scale_above * t);
      }
    }
  }

  // Units and up axis: what the file states, else glTF's metres, else a guess from height.
  Metadata& meta = clip.metadata;
  meta.name = animation.mName.length ? animation.mName.C_Str() : (source.path() ? source.path()->stem().string() : file);
  meta.source_format = "assimp";
  meta.properties.emplace_back("assimp importer", format_name(importer, extension));
  if (settings.up == "z") {
    meta.up = UpAxis::z;
  } else if (settings.up == "auto" && scene_metadata_number(*scene, "UpAxis").value_or(1) == 2) {
    meta.up = UpAxis::z;
  }
  if (settings.unit != "auto") {
    auto unit = parse_length_unit(settings.unit);
    if (!unit)
      throw Error(ErrorCode::usage, "unit must be m, cm, mm, in, ft, cmu, auto or a number of metres, got '" + settings.unit + "'");
    meta.metres_per_unit = unit->metres;
    meta.unit_name = unit->name;
  } else if (auto factor = scene_metadata_number(*scene, "UnitScaleFactor"); factor && *factor > 0) {
    meta.metres_per_unit = *factor * 0.01;  // FBX: centimetres per unit
    meta.unit_name = length_unit_name(meta.metres_per_unit);
  } else if (extension == "gltf" || extension == "glb") {
    meta.metres_per_unit = 1.0;
    meta.unit_name = "m";
  } else {
    LengthUnit guess = guess_length_unit(standing_height(clip));
    meta.metres_per_unit = guess.metres;
    meta.unit_name = guess.name;
    meta.unit_guessed = true;
  }
  return clip;
}

}  // namespace

Clip read(const InputSource& source, const ReadSettings& settings, Diagnostics& diagnostics) {
  namespace fs = std::filesystem;
  const std::string& file = source.name();
  const std::string extension = source.extension();
  const std::string_view bytes = source.bytes();
  // The files a scene may reference: inside the input's folder, or the folder the user named.
  ReferencePolicy policy;
  std::error_code ec;
  if (settings.external_root) {
    policy.root = fs::canonical(*settings.external_root, ec);
    if (ec || !fs::is_directory(*policy.root, ec))
      throw Error(ErrorCode::usage, "external_root: no folder '" + settings.external_root->string() + "'");
  } else if (source.path()) {
    const fs::path folder = source.path()->parent_path().empty() ? fs::path(".") : source.path()->parent_path();
    if (auto canonical = fs::canonical(folder, ec); !ec) policy.root = canonical;
  }
  double budget = motion_budget_bytes(settings.max_memory_mb, bytes.size());
  const GltfFacts gltf = check_structure(bytes, extension, file, budget);
  // A .gltf's buffers are part of its input: their bytes count as the input's, so a large
  // .bin beside a small .gltf reads within the default budget.
  if (source.path() && policy.root) {
    double referenced = 0;
    for (const auto& buffer : gltf.buffers) {
      if (buffer.uri.empty() || buffer.uri.rfind("data:", 0) == 0) continue;
      std::string ignored;
      const std::string named = (source.path()->parent_path() / percent_decoded(buffer.uri)).string();
      if (auto path = admitted(named, policy, ignored)) referenced += static_cast<double>(fs::file_size(*path, ec));
    }
    budget = motion_budget_bytes(settings.max_memory_mb, bytes.size() + static_cast<std::size_t>(referenced));
  }
  policy.budget_bytes = budget;
  // Assimp runs in a child process: whatever a hostile file makes it do there (overflow its
  // stack, abort on an assertion, allocate past the budget) ends as an error naming the file.
  IsolationLimits limits;
  limits.memory_bytes = static_cast<std::size_t>(budget);
  limits.cpu_seconds = 30 + 10 * static_cast<double>(bytes.size()) / 1e6;
  limits.memory_hint = "--opt max_memory=MB";
  const std::string answer = run_isolated(
      [&] {
        CollectedDiagnostics collected;
        const Clip clip = read_in_process(source, settings, policy, collected);
        return encode_diagnostics(collected) + encode_clip(clip);
      },
      limits, file, "Assimp");
  const std::size_t used = replay_diagnostics(answer, diagnostics, file);
  return decode_clip(std::string_view(answer).substr(used), file);
}

}  // namespace mtk::assimp
