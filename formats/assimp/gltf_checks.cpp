// glTF is the one format whose front door mtk owns (it also writes it): the JSON is
// checked here before Assimp reads it, for what Assimp would read differently instead of
// refusing, or crash on.
#include "gltf_checks.hpp"

#include <mtk/detail/nesting.hpp>
#include <mtk/error.hpp>

#include <nlohmann/json.hpp>

#include <climits>
#include <cstring>
#include <optional>

namespace mtk::assimp {

namespace {

// The JSON of a .gltf, or of a .glb's first chunk, and the length of its BIN chunk.
struct GltfParts {
  std::string_view json;
  std::optional<std::uint64_t> bin_length;
};

GltfParts gltf_parts(std::string_view bytes) {
  if (bytes.size() >= 20 && bytes.substr(0, 4) == "glTF") {
    auto u32 = [&](std::size_t at) {
      std::uint32_t v = 0;
      std::memcpy(&v, bytes.data() + at, 4);
      return v;
    };
    const std::uint32_t length = u32(12);
    GltfParts parts{bytes.substr(20, length), std::nullopt};
    const std::size_t bin = 20 + static_cast<std::size_t>(length);
    if (bin <= bytes.size() && bytes.size() - bin >= 8 && u32(bin + 4) == 0x004E4942) parts.bin_length = u32(bin);
    return parts;
  }
  return {bytes, std::nullopt};
}

// The numbers and flags the checks need, gathered by a SAX reader: a position in the
// document is the keys and indices of the open containers.
class FactsReader : public nlohmann::json_sax<nlohmann::json> {
 public:
  struct Sampler {
    long long input = -1, output = -1;
    std::string interpolation = "LINEAR";
  };
  struct Animation {
    std::vector<long long> channel_nodes;  // -1: none
    std::vector<Sampler> samplers;
  };
  std::size_t node_count = 0;
  std::vector<std::pair<std::uint32_t, long long>> children;  // (parent, child) as written
  std::vector<bool> skin_has_inverse_bind;
  std::vector<long long> accessor_counts;  // -1: none
  std::vector<Animation> animations;
  GltfFacts facts;
  bool top_is_object = false;

  bool null() override { return value(nullptr, nullptr, nullptr); }
  bool boolean(bool) override { return value(nullptr, nullptr, nullptr); }
  bool number_integer(number_integer_t v) override {
    const long long n = v;
    return value(v >= 0 ? &n : nullptr, nullptr, nullptr);
  }
  bool number_unsigned(number_unsigned_t v) override {
    const long long n = v > static_cast<number_unsigned_t>(LLONG_MAX) ? LLONG_MAX : static_cast<long long>(v);
    return value(&n, nullptr, nullptr);
  }
  bool number_float(number_float_t, const string_t&) override { return value(nullptr, nullptr, nullptr); }
  bool string(string_t& s) override { return value(nullptr, &s, nullptr); }
  bool binary(binary_t&) override { return value(nullptr, nullptr, nullptr); }
  bool start_object(std::size_t) override {
    if (path_.empty()) top_is_object = true;
    element_begins();
    path_.push_back({false, 0, {}});
    return true;
  }
  bool key(string_t& k) override {
    // Only the first levels' keys matter; deeper ones are not kept.
    path_.back().key = path_.size() <= 6 ? k : std::string();
    if (at({"skins", "#"}) && k == "inverseBindMatrices") skin_has_inverse_bind.back() = true;
    return true;
  }
  bool end_object() override {
    path_.pop_back();
    element_ends();
    return true;
  }
  bool start_array(std::size_t) override {
    element_begins();
    path_.push_back({true, 0, {}});
    return true;
  }
  bool end_array() override {
    if (path_.size() == 2 && path_[0].key == "nodes") node_count = path_.back().index;
    path_.pop_back();
    element_ends();
    return true;
  }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception& e) override {
    error = e.what();
    return false;
  }
  std::string error;

 private:
  struct Level {
    bool array;
    std::size_t index;  // arrays: the element being read
    std::string key;    // objects: the key being read
  };

  // True when the open containers below the top-level object are these: a key names an
  // object's current key, "#" stands for an array.
  bool at(std::initializer_list<const char*> pattern) const {
    if (path_.size() != pattern.size() + 1) return false;
    std::size_t level = 0;
    for (const char* p : pattern) {
      const Level& l = path_[level++];
      if (std::strcmp(p, "#") == 0 ? !l.array : (l.array || l.key != p)) return false;
    }
    return true;
  }
  // Index of the element being read in the array at `level` (1-based from the top object).
  std::size_t index(std::size_t level) const { return path_[level].index; }

  // Called when a value or container starts at the current position.
  void element_begins() {
    if (path_.size() == 2 && path_[1].array) {
      const std::string& top = path_[0].key;
      if (top == "skins") skin_has_inverse_bind.push_back(false);
      if (top == "accessors") accessor_counts.push_back(-1);
      if (top == "animations") animations.emplace_back();
      if (top == "buffers") facts.buffers.emplace_back();
    }
    if (path_.size() == 4 && path_[0].key == "animations" && path_[1].array && path_[3].array) {
      if (path_[2].key == "channels") animations.back().channel_nodes.push_back(-1);
      if (path_[2].key == "samplers") animations.back().samplers.emplace_back();
    }
  }
  void element_ends() {
    if (!path_.empty() && path_.back().array) ++path_.back().index;
  }

  bool value(const long long* number, const std::string* text, std::nullptr_t) {
    element_begins();
    if (path_.size() == 4 && path_[0].key == "nodes" && path_[1].array && path_[2].key == "children" && path_[3].array)
      children.emplace_back(static_cast<std::uint32_t>(index(1)), number ? *number : -1);
    if (path_.size() == 3 && path_[1].array) {
      const std::string& top = path_[0].key;
      const std::string& field = path_[2].key;
      if (top == "accessors" && field == "count" && number) accessor_counts.back() = *number;
      if (top == "buffers" && field == "uri" && text) facts.buffers.back().uri = *text;
      if (top == "buffers" && field == "byteLength" && number) facts.buffers.back().byte_length = static_cast<std::uint64_t>(*number);
    }
    if (path_.size() == 5 && path_[0].key == "animations" && path_[1].array && path_[3].array) {
      const std::string& list = path_[2].key;
      const std::string& field = path_[4].key;
      if (list == "samplers" && number && field == "input") animations.back().samplers.back().input = *number;
      if (list == "samplers" && number && field == "output") animations.back().samplers.back().output = *number;
      if (list == "samplers" && text && field == "interpolation") animations.back().samplers.back().interpolation = *text;
    }
    if (path_.size() == 6 && path_[0].key == "animations" && path_[2].key == "channels" && path_[4].key == "target" &&
        path_[5].key == "node" && number)
      animations.back().channel_nodes.back() = *number;
    element_ends();
    return true;
  }

  std::vector<Level> path_;
};

// The deepest node below a root, refusing a hierarchy Assimp's recursive node walk would
// not survive: deeper than the bound, a node with two parents, or a cycle.
void check_node_hierarchy(const FactsReader& r, const std::string& file) {
  auto fail = [&](const std::string& why) { throw Error(ErrorCode::bad_input, why, SourceLocation{file}); };
  const std::size_t n = r.node_count;
  std::vector<long long> parent(n, -1);
  std::vector<std::uint32_t> first_child(n + 1, 0), order;
  for (const auto& [p, c] : r.children) {
    if (c < 0 || static_cast<std::size_t>(c) >= n) fail("node " + std::to_string(p) + " lists a child that is no node of the file");
    if (parent[static_cast<std::size_t>(c)] >= 0 || static_cast<std::size_t>(c) == p)
      fail("node " + std::to_string(c) + " is the child of more than one node (or of itself): a node hierarchy is a tree");
    parent[static_cast<std::size_t>(c)] = p;
  }
  // Depth of each node from its root, walking up with memo: every node is visited a
  // bounded number of times, and a chain that does not end at a root is a cycle.
  std::vector<int> depth(n, -1);
  std::vector<std::size_t> chain;
  for (std::size_t start = 0; start < n; ++start) {
    std::size_t node = start;
    chain.clear();
    while (depth[node] < 0 && parent[node] >= 0) {
      chain.push_back(node);
      if (chain.size() > n) fail("the node hierarchy has a cycle");
      node = static_cast<std::size_t>(parent[node]);
    }
    int d = depth[node] < 0 ? 0 : depth[node];
    depth[node] = d;
    for (std::size_t k = chain.size(); k-- > 0;) {
      depth[chain[k]] = ++d;
      if (d > max_text_nesting)
        fail("nodes nest deeper than " + std::to_string(max_text_nesting) +
             " levels: no real skeleton does, and Assimp's recursive node walk would run out of stack");
    }
  }
}

}  // namespace

GltfFacts check_gltf(std::string_view bytes, const std::string& file) {
  const GltfParts parts = gltf_parts(bytes);
  check_bracket_nesting(parts.json, file);
  auto fail = [&](const std::string& why) { throw Error(ErrorCode::bad_input, why, SourceLocation{file}); };
  FactsReader r;
  const bool ok = nlohmann::json::sax_parse(parts.json, &r, nlohmann::json::input_format_t::json, true);
  // glTF is UTF-8 JSON; Assimp's parser takes what is neither and crashes further on.
  if (!ok) fail("the glTF JSON is not valid UTF-8 JSON (" + r.error + ")");
  if (!r.top_is_object) fail("the glTF JSON is not an object");
  check_node_hierarchy(r, file);
  // Assimp 5.2 dereferences a skin's inverse bind matrices without checking they exist
  // (the spec lets them default to identity): such a file would crash it.
  for (std::size_t k = 0; k < r.skin_has_inverse_bind.size(); ++k)
    if (!r.skin_has_inverse_bind[k])
      fail("skin " + std::to_string(k) + " has no inverseBindMatrices, which Assimp cannot read (add identity matrices)");
  // A .glb buffer read from the BIN chunk must fit in it: Assimp reads past it otherwise.
  if (parts.bin_length)
    for (std::size_t b = 0; b < r.facts.buffers.size(); ++b)
      if (r.facts.buffers[b].uri.empty() && r.facts.buffers[b].byte_length > *parts.bin_length)
        fail("buffer " + std::to_string(b) + " declares " + std::to_string(r.facts.buffers[b].byte_length) +
             " bytes, the BIN chunk holds " + std::to_string(*parts.bin_length));
  auto count_of = [&](long long index) -> long long {
    return index >= 0 && static_cast<std::size_t>(index) < r.accessor_counts.size() ? r.accessor_counts[static_cast<std::size_t>(index)]
                                                                                    : -1;
  };
  for (std::size_t a = 0; a < r.animations.size(); ++a) {
    const auto& animation = r.animations[a];
    // Assimp 5.2 dereferences a channel's target node without checking it is there (the
    // spec lets an extension name the target instead): such a file would crash it.
    for (std::size_t c = 0; c < animation.channel_nodes.size(); ++c)
      if (animation.channel_nodes[c] < 0 || static_cast<std::size_t>(animation.channel_nodes[c]) >= r.node_count)
        fail("animation " + std::to_string(a) + ", channel " + std::to_string(c) +
             " has no target node of the file, which Assimp cannot read");
    for (std::size_t s = 0; s < animation.samplers.size(); ++s) {
      const auto& sampler = animation.samplers[s];
      const long long keys = count_of(sampler.input), values = count_of(sampler.output);
      if (keys < 0 || values < 0) continue;
      // Values per key: a rotation has one quaternion, a CUBICSPLINE key three (in-tangent,
      // value, out-tangent); morph weights have several, a whole multiple.
      const long long per_key = sampler.interpolation == "CUBICSPLINE" ? 3 : 1;
      if (keys == 0 || values % (keys * per_key) != 0)
        fail("animation " + std::to_string(a) + ", sampler " + std::to_string(s) + ": " + sampler.interpolation + " with " +
             std::to_string(keys) + " keys needs " +
             (per_key == 3 ? "three outputs per key (" + std::to_string(3 * keys) + ")" : std::to_string(keys) + " outputs") +
             ", the file has " + std::to_string(values));
    }
  }
  return r.facts;
}

}  // namespace mtk::assimp
