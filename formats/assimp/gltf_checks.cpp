// glTF is the one format whose front door mtk owns (it also writes it): the JSON is
// checked here before Assimp reads it, for what Assimp would read differently instead of
// refusing.
#include "gltf_checks.hpp"

#include <mtk/detail/nesting.hpp>
#include <mtk/error.hpp>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <cstring>

namespace mtk::assimp {

namespace {

// The JSON of a .gltf, or of a .glb's first chunk.
std::string_view gltf_json(std::string_view bytes) {
  if (bytes.size() >= 20 && bytes.substr(0, 4) == "glTF") {
    std::uint32_t length = 0;
    std::memcpy(&length, bytes.data() + 12, 4);
    return bytes.substr(20, length);
  }
  return bytes;
}

}  // namespace

void check_gltf(std::string_view bytes, const std::string& file) {
  const std::string_view text = gltf_json(bytes);
  check_bracket_nesting(text, file);
  auto fail = [&](const std::string& why) { throw Error(ErrorCode::bad_input, why, SourceLocation{file}); };
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // glTF is UTF-8 JSON; Assimp's parser takes what is neither and crashes further on.
    fail(std::string("the glTF JSON is not valid UTF-8 JSON (") + e.what() + ")");
  }
  if (!json.is_object()) fail("the glTF JSON is not an object");
  // Assimp 5.2 dereferences a skin's inverse bind matrices without checking they exist
  // (the spec lets them default to identity): such a file would crash it.
  if (const auto skins = json.find("skins"); skins != json.end() && skins->is_array())
    for (std::size_t k = 0; k < skins->size(); ++k)
      if (!(*skins)[k].is_object() || !(*skins)[k].contains("inverseBindMatrices"))
        fail("skin " + std::to_string(k) + " has no inverseBindMatrices, which Assimp cannot read (add identity matrices)");
  const auto accessors = json.find("accessors");
  auto count_of = [&](const nlohmann::json& index) -> long long {
    if (!index.is_number_unsigned() || accessors == json.end() || !accessors->is_array() || index.get<std::size_t>() >= accessors->size())
      return -1;
    const auto& accessor = (*accessors)[index.get<std::size_t>()];
    const auto count = accessor.find("count");
    return count != accessor.end() && count->is_number_unsigned() ? count->get<long long>() : -1;
  };
  const auto animations = json.find("animations");
  if (animations == json.end() || !animations->is_array()) return;
  const auto nodes = json.find("nodes");
  const std::size_t node_count = nodes != json.end() && nodes->is_array() ? nodes->size() : 0;
  for (std::size_t a = 0; a < animations->size(); ++a) {
    if (!(*animations)[a].is_object()) continue;
    // Assimp 5.2 dereferences a channel's target node without checking it is there (the
    // spec lets an extension name the target instead): such a file would crash it.
    if (const auto channels = (*animations)[a].find("channels"); channels != (*animations)[a].end() && channels->is_array())
      for (std::size_t c = 0; c < channels->size(); ++c) {
        const auto& channel = (*channels)[c];
        const nlohmann::json* target = channel.is_object() && channel.contains("target") ? &channel["target"] : nullptr;
        const bool has_node = target && target->is_object() && target->contains("node") && (*target)["node"].is_number_unsigned() &&
                              (*target)["node"].get<std::size_t>() < node_count;
        if (!has_node)
          fail("animation " + std::to_string(a) + ", channel " + std::to_string(c) +
               " has no target node of the file, which Assimp cannot read");
      }
    const auto samplers = (*animations)[a].find("samplers");
    if (samplers == (*animations)[a].end() || !samplers->is_array()) continue;
    for (std::size_t s = 0; s < samplers->size(); ++s) {
      const auto& sampler = (*samplers)[s];
      if (!sampler.is_object() || !sampler.contains("input") || !sampler.contains("output")) continue;
      const long long keys = count_of(sampler["input"]), values = count_of(sampler["output"]);
      if (keys < 0 || values < 0) continue;
      const std::string interpolation = sampler.value("interpolation", std::string("LINEAR"));
      // Values per key: a rotation has one quaternion, a CUBICSPLINE key three (in-tangent,
      // value, out-tangent); morph weights have several, a whole multiple.
      const long long per_key = interpolation == "CUBICSPLINE" ? 3 : 1;
      if (keys == 0 || values % (keys * per_key) != 0)
        fail("animation " + std::to_string(a) + ", sampler " + std::to_string(s) + ": " + interpolation + " with " + std::to_string(keys) +
             " keys needs " +
             (per_key == 3 ? "three outputs per key (" + std::to_string(3 * keys) + ")" : std::to_string(keys) + " outputs") +
             ", the file has " + std::to_string(values));
    }
  }
}

}  // namespace mtk::assimp
