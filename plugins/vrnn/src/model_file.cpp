#include "model_file.hpp"
#include "controls.hpp"

#include <mtk/detail/nesting.hpp>
#include <mtk/error.hpp>
#include <mtk/io.hpp>

#include <zlib.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <tuple>

namespace mtk::vrnn {

namespace {

constexpr char magic[8] = {'M', 'T', 'K', 'V', 'R', 'N', 'N', '\n'};
constexpr std::size_t prefix_size = 8 + 4 + 4 + 8 + 4;
constexpr int max_dimension = 4096;

template <class T>
void put(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));  // the machine is little-endian (x86-64, arm64)
  out.append(bytes, sizeof(T));
}
template <class T>
T get(std::string_view bytes, std::size_t at) {
  T value;
  std::memcpy(&value, bytes.data() + at, sizeof(T));
  return value;
}

std::uint32_t checksum(std::string_view bytes) {
  uLong crc = crc32(0L, Z_NULL, 0);
  std::size_t done = 0;
  while (done < bytes.size()) {
    const auto n = static_cast<uInt>(std::min<std::size_t>(bytes.size() - done, 1u << 30));
    crc = crc32(crc, reinterpret_cast<const Bytef*>(bytes.data() + done), n);
    done += n;
  }
  return static_cast<std::uint32_t>(crc);
}

nlohmann::json vec(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

std::string encode_model(const Model& model) {
  const Dims& d = model.config.dims;
  nlohmann::json header = {
      {"format", "mtk-vrnn"},
      {"dims", {{"x", d.x}, {"f1", d.f1}, {"f2", d.f2}, {"z", d.z}, {"h", d.h}, {"psi", d.psi}, {"decoder_uses_h", d.decoder_uses_h}}},
      {"standard_first_prior", model.config.standard_first_prior},
      {"kl_weight", model.kl_weight},
      {"feature_fps", feature_fps},
      {"feature_kind", feature_kind_name(model.kind)},
      {"features", feature_names(model.kind, model.contacts)},
      {"start_frames", model.start_frames},
      {"mean", model.mean},
      {"std", model.stdev},
      {"record", model.record},
      {"state", model.state},
  };
  if (model.contacts) header["feature_contacts"] = true;  // absent in models without them: their files stay as they were
  if (model.controls) {
    header["feature_controls"] = true;
    std::vector<std::string> names = header["features"].get<std::vector<std::string>>(), more = control_names();
    names.insert(names.end(), more.begin(), more.end());
    header["features"] = names;
  }
  if (!model.actions.empty()) {  // absent in models without them, as above
    header["feature_actions"] = model.actions;
    header["start_actions"] = model.start_actions;
    std::vector<std::string> names = header["features"].get<std::vector<std::string>>();
    for (const std::string& a : model.actions) names.push_back("action_" + a);
    header["features"] = names;
  }
  nlohmann::json rest = nlohmann::json::array();
  for (const Vec3& v : model.rest_offsets) rest.push_back(vec(v));
  header["rest_offsets"] = rest;
  std::vector<std::pair<std::string, const Buffer<float>*>> blobs = {{"params", &model.params}};
  if (!model.starts.empty()) blobs.emplace_back("starts", &model.starts);
  for (const auto& [name, values] : model.extra) blobs.emplace_back(name, &values);
  nlohmann::json list = nlohmann::json::array();
  std::string blob_bytes;
  for (const auto& [name, values] : blobs) {
    list.push_back({{"name", name}, {"count", values->size()}});
    blob_bytes.append(reinterpret_cast<const char*>(values->data()), values->size() * sizeof(float));
  }
  header["blobs"] = list;
  const std::string text = header.dump(1);
  std::string out(magic, sizeof magic);
  put<std::uint32_t>(out, model_format_version);
  put<std::uint32_t>(out, static_cast<std::uint32_t>(text.size()));
  put<std::uint64_t>(out, blob_bytes.size());
  put<std::uint32_t>(out, checksum(text + blob_bytes));
  out += text;
  out += blob_bytes;
  return out;
}

Model decode_model(std::string_view bytes, const std::string& what) {
  auto fail = [&](const std::string& why) { return Error(ErrorCode::bad_input, why, SourceLocation{what, 0, 0}); };
  // A whole number in [low, high]: get<int>() took 4294967297 as 1.
  auto whole = [&](const nlohmann::json& value, const char* name, long long low, long long high) {
    if (!value.is_number_integer()) throw fail(std::string("model header: ") + name + " is not a whole number");
    const bool negative = value.is_number_unsigned() ? false : value.get<long long>() < 0;
    const long long v =
        negative ? value.get<long long>() : static_cast<long long>(std::min<std::uint64_t>(value.get<std::uint64_t>(), LLONG_MAX));
    if (v < low || v > high)
      throw fail(std::string("model header: ") + name + " is " + value.dump() + ", outside " + std::to_string(low) + "-" +
                 std::to_string(high));
    return v;
  };
  if (bytes.size() < prefix_size || std::memcmp(bytes.data(), magic, sizeof magic) != 0)
    throw fail(bytes.size() < sizeof magic ? "not an mtk VRNN model (file too short)" : "not an mtk VRNN model (bad magic number)");
  const auto version = get<std::uint32_t>(bytes, 8);
  if (version != model_format_version)
    throw fail("VRNN model format version " + std::to_string(version) + ", this mtk reads version " + std::to_string(model_format_version) +
               " (retrain it or use a matching mtk)");
  const auto header_size = get<std::uint32_t>(bytes, 12);
  const auto blob_size = get<std::uint64_t>(bytes, 16);
  const auto crc = get<std::uint32_t>(bytes, 24);
  const std::size_t body = bytes.size() - prefix_size;
  if (header_size > body || blob_size != body - header_size)
    throw fail("model file is truncated or has trailing bytes (" + std::to_string(bytes.size()) + " bytes, header says " +
               std::to_string(prefix_size + header_size + blob_size) + ")");
  if (checksum(bytes.substr(prefix_size)) != crc) throw fail("model file is corrupted (checksum mismatch)");

  // Copying a JSON value recurses: a header nesting 200,000 arrays would overflow the stack.
  check_bracket_nesting(bytes.substr(prefix_size, header_size), what, 64);
  nlohmann::json header = nlohmann::json::parse(bytes.substr(prefix_size, header_size), nullptr, false);
  if (header.is_discarded() || !header.is_object()) throw fail("model header is not valid JSON");
  Model model;
  try {
    const auto& d = header.at("dims");
    Dims& dims = model.config.dims;
    auto dim = [&](const char* name) { return static_cast<int>(whole(d.at(name), name, 1, max_dimension)); };
    dims.x = dim("x"), dims.f1 = dim("f1"), dims.f2 = dim("f2"), dims.z = dim("z"), dims.h = dim("h"), dims.psi = dim("psi");
    dims.decoder_uses_h = d.at("decoder_uses_h").get<bool>();
    for (int v : {dims.f1, dims.f2, dims.z, dims.h, dims.psi})
      if (v < 1 || v > max_dimension) throw fail("model has an impossible layer size " + std::to_string(v));
    const std::string kind = header.value("feature_kind", std::string("positions"));
    if (kind != "positions" && kind != "rotations") throw fail("model has unknown features '" + kind + "' (positions or rotations)");
    model.kind = kind == "rotations" ? FeatureKind::rotations : FeatureKind::positions;
    model.contacts = header.contains("feature_contacts") && header.at("feature_contacts").get<bool>();
    if (model.contacts && model.kind != FeatureKind::rotations) throw fail("model has contact columns without rotation features");
    model.controls = header.contains("feature_controls") && header.at("feature_controls").get<bool>();
    if (model.controls && model.kind != FeatureKind::rotations) throw fail("model has steering columns without rotation features");
    if (header.contains("feature_actions")) {
      model.actions = header.at("feature_actions").get<std::vector<std::string>>();
      if (model.actions.empty() || model.actions.size() > 256) throw fail("model has an empty or oversized action list");
      for (std::size_t a = 0; a < model.actions.size(); ++a) {
        const std::string& name = model.actions[a];
        if (name.empty() || name.size() > 64 ||
            std::find(model.actions.begin(), model.actions.begin() + static_cast<std::ptrdiff_t>(a), name) !=
                model.actions.begin() + static_cast<std::ptrdiff_t>(a))
          throw fail("model action names must be unique and 1-64 characters");
      }
      model.start_actions = header.at("start_actions").get<std::vector<int>>();
      for (int a : model.start_actions)
        if (a < -1 || a >= static_cast<int>(model.actions.size())) throw fail("model start action is out of range");
    }
    const int action_count = static_cast<int>(model.actions.size());
    const int expected_x = feature_count(model.kind, model.contacts) + (model.controls ? control_columns : 0) + action_count;
    dims.inputs_only = (model.controls ? control_columns : 0) + action_count;
    if (dims.x != expected_x)
      throw fail("model expects " + std::to_string(dims.x) + " " + kind + (model.contacts ? " and contact" : "") +
                 (model.controls ? " and steering" : "") + (action_count ? " and action" : "") + " features per frame, mtk computes " +
                 std::to_string(expected_x));
    model.start_frames =
        header.contains("start_frames") ? static_cast<int>(whole(header.at("start_frames"), "start_frames", 0, 100000)) : 0;
    model.config.standard_first_prior = header.at("standard_first_prior").get<bool>();
    model.kl_weight = header.at("kl_weight").get<double>();
    model.mean = header.at("mean").get<std::vector<double>>();
    model.stdev = header.at("std").get<std::vector<double>>();
    if (model.mean.size() != static_cast<std::size_t>(dims.x) || model.stdev.size() != static_cast<std::size_t>(dims.x))
      throw fail("model standardization has the wrong size");
    for (std::size_t i = 0; i < model.mean.size(); ++i)
      if (!std::isfinite(model.mean[i]) || !std::isfinite(model.stdev[i]) || !(model.stdev[i] > 0))
        throw fail("model standardization is not finite and positive");
    const auto& rest = header.at("rest_offsets");
    if (!rest.is_array() || rest.size() != rig_joints) throw fail("model rest offsets have the wrong size");
    for (int j = 0; j < rig_joints; ++j) {
      auto v = rest.at(static_cast<std::size_t>(j)).get<std::vector<double>>();
      if (v.size() != 3 || !std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))
        throw fail("model rest offset is not a finite 3-vector");
      model.rest_offsets[static_cast<std::size_t>(j)] = Vec3(v[0], v[1], v[2]);
    }
    if (header.contains("record")) model.record = header.at("record");
    // What generation reads back from the record: a wrong one would fail later, nameless.
    if (!model.record.is_null() && !model.record.is_object()) throw fail("model record is not an object");
    for (const auto& [key, low, high] : {std::tuple<const char*, double, double>{"smooth_hz", 0.0, 1000.0},
                                         {"temperature", 0.0, 10.0},
                                         {"latent_correlation", 0.0, 0.99},
                                         {"trunk_smooth_hz", 0.0, 1000.0}})
      if (model.record.is_object() && model.record.contains(key)) {
        const auto& v = model.record.at(key);
        if (!v.is_number() || !(v.get<double>() >= low) || !(v.get<double>() <= high))
          throw fail(std::string("model record: ") + key + " is " + v.dump() + ", not a number in " + std::to_string(low).substr(0, 3) +
                     "-" + std::to_string(static_cast<int>(high)));
      }
    if (header.contains("state")) model.state = header.at("state");
    std::size_t offset = prefix_size + header_size;
    const std::size_t end = bytes.size();
    for (const auto& blob : header.at("blobs")) {
      const auto name = blob.at("name").get<std::string>();
      const auto count = static_cast<std::uint64_t>(whole(blob.at("count"), "a blob's count", 0, LLONG_MAX));
      if (count > (end - offset) / sizeof(float)) throw fail("model blob '" + name + "' runs past the end of the file");
      Buffer<float> values(static_cast<std::size_t>(count));
      std::memcpy(values.data(), bytes.data() + offset, values.size() * sizeof(float));
      offset += values.size() * sizeof(float);
      for (float v : values)
        if (!std::isfinite(v)) throw fail("model blob '" + name + "' holds a non-finite value");
      if (name == "params")
        model.params = std::move(values);
      else if (name == "starts")
        model.starts = std::move(values);
      else
        model.extra[name] = std::move(values);
    }
    if (offset != end) throw fail("model blobs do not fill the file");
  } catch (const nlohmann::json::exception& e) {
    throw fail(std::string("model header is incomplete: ") + e.what());
  }
  const std::size_t snippet = static_cast<std::size_t>(model.start_frames) * static_cast<std::size_t>(model.config.dims.x);
  if ((model.start_frames == 0) != model.starts.empty() || (snippet > 0 && model.starts.size() % snippet != 0))
    throw fail("model start snippets do not fit their length of " + std::to_string(model.start_frames) + " frames");
  if (!model.actions.empty() && model.start_actions.size() != static_cast<std::size_t>(model.start_count()))
    throw fail("model start actions do not match its starts");
  const std::size_t expected = model.layout().size();
  if (model.params.size() != expected)
    throw fail("model has " + std::to_string(model.params.size()) + " parameters, its sizes need " + std::to_string(expected));
  return model;
}

void save_model(const Model& model, const std::filesystem::path& path) {
  FileOutputSink sink(path);
  const std::string bytes = encode_model(model);
  sink.stream().write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  sink.commit();
}

Model load_model(const std::filesystem::path& path) {
  InputSource source = InputSource::from_file(path);
  return decode_model(source.bytes(), path.string());
}

}  // namespace mtk::vrnn
