// The Python module mtk._mtk: the same registry as the mtk command (every built-in plugin,
// outside plugins from MTK_PLUGIN_PATH), clips as NumPy arrays. mtk/__init__.py re-exports
// it and adds progress bars. Work runs with the GIL released; Python objects are touched
// only before and after.
#include <mtk/fk.hpp>
#include <mtk/mtk.hpp>

// The VRNN's feature code, called directly: libmtk carries it (formats/ and plugins/ are
// linked into libmtk), and mtk.features() needs it for a clip in memory, not a file.
#include "features.hpp"
#include "rig.hpp"

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <array>
#include <cmath>
#include <cstring>
#include <optional>
#include <sstream>
#include <streambuf>

namespace py = pybind11;
using namespace pybind11::literals;

namespace mtk::python {
namespace {

static_assert(sizeof(Quat) == 4 * sizeof(double), "quaternions are stored as 4 packed doubles");
static_assert(sizeof(Vec3) == 3 * sizeof(double), "vectors are stored as 3 packed doubles");

Registry& registry() {
  static Registry* instance = [] {
    auto* r = new Registry;  // lives as long as the process: plugins are never unloaded
    load_plugins(*r);
    return r;
  }();
  return *instance;
}

// Warnings and notes collected while the GIL is released, reported as Python warnings after.
struct Collected : CollectedDiagnostics {
  void report() const {
    if (warnings.empty()) return;
    py::object warn = py::module_::import("warnings").attr("warn");
    py::object category = py::module_::import("mtk").attr("Warning");
    for (const auto& w : warnings) warn(w, category, 3);
  }
};

// A keyword value as the option's text: True -> "true", 6 -> "6", 0.1 -> "0.1", a path -> its text.
std::string option_text(py::handle value) {
  if (py::isinstance<py::bool_>(value)) return value.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::float_>(value)) return py::repr(value).cast<std::string>();
  if (py::hasattr(value, "__fspath__")) return py::module_::import("os").attr("fspath")(value).cast<std::string>();
  if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
    std::string out;
    for (auto item : value) out += (out.empty() ? "" : ",") + option_text(item);
    return out;
  }
  return py::str(value).cast<std::string>();
}

// Keyword options by name (rotation_order=...: keys are spelled with '_', as Python's are).
OptionValues options_of(const py::dict& given) {
  OptionValues out;
  for (auto [key, value] : given)
    if (!value.is_none()) out[key.cast<std::string>()] = option_text(value);
  return out;
}

// The same input road as the command line: keywords become KEY=VALUE assignments that
// mtk::open_input routes to the importer (and, for convert, the exporter).
InputSpec input_spec(const std::string& file, const py::object& skeleton, const std::string& format, const py::dict& kwargs) {
  InputSpec spec;
  spec.paths = {file};
  spec.from = format;
  spec.skeleton = skeleton.is_none() ? std::string() : option_text(skeleton);
  for (const auto& [key, value] : options_of(kwargs)) spec.options.push_back(key + "=" + value);
  return spec;
}

std::string path_text(const py::handle& path) { return option_text(path); }

Clip read_clip(const py::object& path, const py::object& skeleton, const std::string& format, const py::kwargs& kwargs) {
  const InputSpec spec = input_spec(path_text(path), skeleton, format, kwargs);
  Collected diagnostics;
  Clip clip;
  {
    py::gil_scoped_release release;
    clip = read_input(registry(), spec, spec.paths[0], diagnostics);
  }
  diagnostics.report();
  return clip;
}

// A clip from a file's bytes held in memory (Clip.from_positions hands the positions
// importer an .npz it made), `name` standing for the file in messages.
Clip read_bytes(const py::bytes& data, const std::string& name, const std::string& format, const py::kwargs& kwargs) {
  const InputSource source = InputSource::from_memory(std::string(data), name);
  const Importer& importer = registry().importer_for(source, format);
  std::vector<std::string> assignments;
  for (const auto& [key, value] : options_of(kwargs)) assignments.push_back(key + "=" + value);
  OptionValues options, unused;
  route_options(assignments, &importer, nullptr, options, unused, &registry());
  Collected diagnostics;
  Clip clip;
  {
    py::gil_scoped_release release;
    clip = registry().read(importer, source, options, diagnostics);
  }
  diagnostics.report();
  return clip;
}

void write_clip(const Clip& clip, const py::object& path, const std::string& format, const py::kwargs& kwargs) {
  const std::string file = path_text(path);
  const Exporter& exporter = registry().exporter_for(file, format);
  const OptionValues options = options_of(kwargs);
  Collected diagnostics;
  {
    py::gil_scoped_release release;
    FileOutputSink sink(file);
    registry().write(exporter, clip, sink, options, diagnostics);
    sink.commit();
  }
  diagnostics.report();
}

Clip apply_filters(Clip clip, const std::vector<std::pair<std::string, OptionValues>>& chain, Collected& diagnostics) {
  for (const auto& [name, options] : chain) clip = registry().apply(registry().filter(name), std::move(clip), options, diagnostics);
  return clip;
}

// One filter by name with keyword options, or a chain of specs ("lowpass:cutoff=6").
std::vector<std::pair<std::string, OptionValues>> filter_chain(const std::vector<std::string>& specs, const py::dict& kwargs) {
  if (specs.size() == 1 && specs[0].find(':') == std::string::npos && kwargs.size() > 0) {
    const Filter& filter = registry().filter(specs[0]);
    OptionValues options = options_of(kwargs);
    Options::resolve(filter.info().options, options, "filter " + filter.info().name);
    return {{specs[0], options}};
  }
  if (kwargs.size() > 0)
    throw Error(ErrorCode::usage,
                "keyword options go with one filter name: apply(\"lowpass\", cutoff=6); a chain takes \"name:key=value\" specs");
  return resolve_filter_specs(registry(), specs);
}

// A new clip through a resolved chain, without the GIL.
Clip filtered(const Clip& clip, const std::vector<std::pair<std::string, OptionValues>>& chain) {
  Collected diagnostics;
  Clip out;
  {
    py::gil_scoped_release release;
    out = apply_filters(clip, chain, diagnostics);
  }
  diagnostics.report();
  return out;
}

// convert(src, dst, filters, ...): keyword options go to the importer, the exporter or both,
// whichever declares them (as mtk convert --opt does).
void convert(const py::object& source_path, const py::object& output_path, const std::vector<std::string>& filters,
             const py::object& skeleton, const std::string& from, const std::string& to, const py::kwargs& kwargs) {
  const InputSpec spec = input_spec(path_text(source_path), skeleton, from, kwargs);
  const std::string out = path_text(output_path);
  const auto chain = resolve_filter_specs(registry(), filters);
  const Exporter& exporter = registry().exporter_for(out, to);
  Collected diagnostics;
  {
    py::gil_scoped_release release;
    const OpenedInput input = open_input(registry(), spec, spec.paths[0], &exporter);
    Clip clip = apply_filters(registry().read(*input.importer, input.source, input.importer_options, diagnostics), chain, diagnostics);
    FileOutputSink sink(out);
    registry().write(exporter, clip, sink, input.exporter_options, diagnostics);
    sink.commit();
  }
  diagnostics.report();
}

py::list plugin_list() {
  py::list out;
  for (const auto& record : registry().plugins()) {
    const PluginInfo& info = record.plugin->info();
    py::list options;
    for (const auto& spec : info.options) {
      py::dict o("name"_a = spec.name, "type"_a = to_string(spec.type), "help"_a = spec.help);
      o["default"] = spec.default_value.empty() ? py::object(py::none()) : py::object(py::str(spec.default_value));
      if (!spec.choices.empty()) o["choices"] = spec.choices;
      if (std::isfinite(spec.minimum)) o["minimum"] = spec.minimum;
      if (std::isfinite(spec.maximum)) o["maximum"] = spec.maximum;
      options.append(o);
    }
    out.append(py::dict("name"_a = info.name, "kind"_a = to_string(record.plugin->kind()), "description"_a = info.description,
                        "extensions"_a = info.extensions, "options"_a = options, "has_motion"_a = info.has_motion,
                        "origin"_a = record.origin, "version"_a = record.version));
  }
  return out;
}

// Arrays -------------------------------------------------------------------------------

py::array read_only(py::array a) {
  a.attr("setflags")("write"_a = false);
  return a;
}

// Quaternions as (x, y, z, w) or (w, x, y, z).
bool scalar_first(const std::string& order) {
  if (order == "xyzw") return false;
  if (order == "wxyz") return true;
  throw Error(ErrorCode::usage, "order must be \"xyzw\" (scalar last, Eigen and SciPy) or \"wxyz\" (scalar first), got \"" + order + "\"");
}

py::array positions(const Clip& clip) {
  const auto frames = static_cast<py::ssize_t>(clip.motion.frame_count()), joints = static_cast<py::ssize_t>(clip.skeleton.size());
  py::array_t<double> out({frames, joints, py::ssize_t{3}});
  double* data = out.mutable_data();
  {
    py::gil_scoped_release release;
    std::vector<Quat> rotations(static_cast<std::size_t>(joints));
    std::vector<Vec3> world(static_cast<std::size_t>(joints));
    for (int f = 0; f < clip.motion.frame_count(); ++f) {
      world_pose(clip.skeleton, clip.motion, f, rotations, world);
      for (std::size_t j = 0; j < world.size(); ++j)
        for (int a = 0; a < 3; ++a) *data++ = world[j][a];
    }
  }
  return out;
}

// Foot contacts (after the contacts filter) as bool (frames, K); (frames, 0) when none.
py::array contacts(const Clip& clip) {
  const auto frames = static_cast<py::ssize_t>(clip.motion.frame_count());
  const auto k = static_cast<py::ssize_t>(clip.contacts.joints.size());
  py::array_t<bool> out({frames, k});
  bool* data = out.mutable_data();
  for (unsigned char flag : clip.contacts.flags) *data++ = flag != 0;
  return out;
}

// Markers (C3D) as float64 (frames, M, 3) in the clip's unit, NaN where not seen.
py::array markers(const Clip& clip) {
  const auto frames = static_cast<py::ssize_t>(clip.motion.frame_count());
  const auto m = static_cast<py::ssize_t>(clip.markers.count());
  py::array_t<double> out({frames, m, py::ssize_t{3}});
  double* data = out.mutable_data();
  for (const Vec3& p : clip.markers.positions)
    for (int a = 0; a < 3; ++a) *data++ = p[a];
  return out;
}

py::array rotations(py::object self, const std::string& space, const std::string& order) {
  const Clip& clip = self.cast<const Clip&>();
  const bool first = scalar_first(order);
  const auto frames = static_cast<py::ssize_t>(clip.motion.frame_count()), joints = static_cast<py::ssize_t>(clip.skeleton.size());
  if (space == "local" && !first) {
    // Eigen keeps (x, y, z, w): a view of the clip's own storage, kept alive by the clip.
    const double* data = clip.motion.rotations().empty() ? nullptr : clip.motion.rotations().front().coeffs().data();
    if (!data) return py::array_t<double>({frames, joints, py::ssize_t{4}});
    return read_only(py::array_t<double>({frames, joints, py::ssize_t{4}}, data, self));
  }
  if (space != "local" && space != "world") throw Error(ErrorCode::usage, "space must be \"local\" or \"world\", got \"" + space + "\"");
  py::array_t<double> out({frames, joints, py::ssize_t{4}});
  double* data = out.mutable_data();
  {
    py::gil_scoped_release release;
    std::vector<Quat> world(static_cast<std::size_t>(joints));
    std::vector<Vec3> positions(static_cast<std::size_t>(joints));
    for (int f = 0; f < clip.motion.frame_count(); ++f) {
      if (space == "world") world_pose(clip.skeleton, clip.motion, f, world, positions);
      for (int j = 0; j < joints; ++j) {
        const Quat& q = space == "world" ? world[static_cast<std::size_t>(j)] : clip.motion.rotation(f, j);
        if (first) *data++ = q.w();
        *data++ = q.x();
        *data++ = q.y();
        *data++ = q.z();
        if (!first) *data++ = q.w();
      }
    }
  }
  return out;
}

py::array root_translation(py::object self) {
  const Clip& clip = self.cast<const Clip&>();
  const auto frames = static_cast<py::ssize_t>(clip.motion.frame_count());
  if (clip.skeleton.size() == 0) throw Error(ErrorCode::usage, "the clip has no joints");
  const int track = clip.motion.track_of(0);
  if (track >= 0 && frames > 0) {
    // The root's track inside the frame-major translation storage: a strided view.
    const auto tracks = static_cast<py::ssize_t>(clip.motion.translated_joints().size());
    const double* data = clip.motion.translations()[static_cast<std::size_t>(track)].data();
    return read_only(py::array_t<double>({frames, py::ssize_t{3}}, {tracks * py::ssize_t{24}, py::ssize_t{8}}, data, self));
  }
  py::array_t<double> out({frames, py::ssize_t{3}});
  double* data = out.mutable_data();
  for (py::ssize_t f = 0; f < frames; ++f)
    for (int a = 0; a < 3; ++a) *data++ = clip.skeleton[0].offset[a];
  return out;
}

py::array offsets(const Clip& clip) {
  py::array_t<double> out({static_cast<py::ssize_t>(clip.skeleton.size()), py::ssize_t{3}});
  double* data = out.mutable_data();
  for (const Joint& j : clip.skeleton.joints)
    for (int a = 0; a < 3; ++a) *data++ = j.offset[a];
  return out;
}

py::array parents(const Clip& clip) {
  py::array_t<std::int32_t> out(static_cast<py::ssize_t>(clip.skeleton.size()));
  std::int32_t* data = out.mutable_data();
  for (const Joint& j : clip.skeleton.joints) *data++ = j.parent;
  return out;
}

// A clip from a user's arrays: names, parents (-1 for a root, parents before children),
// rest offsets, local rotations (frames, joints, 4) and the root's translation (frames, 3).
Clip from_arrays(const std::vector<std::string>& names, py::array_t<std::int64_t, py::array::c_style | py::array::forcecast> parent_array,
                 py::array_t<double, py::array::c_style | py::array::forcecast> offset_array,
                 py::array_t<double, py::array::c_style | py::array::forcecast> rotation_array, py::object root_translation_array,
                 double fps, const std::string& order, const std::string& rotation_order, double metres_per_unit, const std::string& up,
                 const std::string& name) {
  const bool first = scalar_first(order);
  const auto joints = static_cast<py::ssize_t>(names.size());
  auto shape_error = [](const std::string& what, const py::array& a, const std::string& expected) {
    std::string got;
    for (py::ssize_t k = 0; k < a.ndim(); ++k) got += (k ? ", " : "") + std::to_string(a.shape(k));
    return Error(ErrorCode::usage, what + " must have shape " + expected + ", got (" + got + ")");
  };
  if (parent_array.ndim() != 1 || parent_array.shape(0) != joints)
    throw shape_error("parents", parent_array, "(joints,) = (" + std::to_string(joints) + ",)");
  if (offset_array.ndim() != 2 || offset_array.shape(0) != joints || offset_array.shape(1) != 3)
    throw shape_error("offsets", offset_array, "(joints, 3) = (" + std::to_string(joints) + ", 3)");
  if (rotation_array.ndim() != 3 || rotation_array.shape(1) != joints || rotation_array.shape(2) != 4)
    throw shape_error("rotations", rotation_array, "(frames, joints, 4) = (frames, " + std::to_string(joints) + ", 4)");
  const auto frames = rotation_array.shape(0);
  std::string axes = rotation_order;
  std::transform(axes.begin(), axes.end(), axes.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (axes.size() != 3 || std::count(axes.begin(), axes.end(), 'x') != 1 || std::count(axes.begin(), axes.end(), 'y') != 1 ||
      std::count(axes.begin(), axes.end(), 'z') != 1)
    throw Error(
        ErrorCode::usage,
        "rotation_order must be a permutation of xyz (the Euler channels written to BVH, outermost first), got \"" + rotation_order + "\"");
  if (up != "y" && up != "z" && up != "Y" && up != "Z") throw Error(ErrorCode::usage, "up must be \"y\" or \"z\", got \"" + up + "\"");

  Clip clip;
  clip.metadata.name = name;
  clip.metadata.source_format = "arrays";
  clip.metadata.metres_per_unit = metres_per_unit;
  clip.metadata.unit_name = std::to_string(metres_per_unit) + " m";
  clip.metadata.up = (up == "z" || up == "Z") ? UpAxis::z : UpAxis::y;
  const auto parent_view = parent_array.unchecked<1>();
  const auto offset_view = offset_array.unchecked<2>();
  const bool translated = !root_translation_array.is_none();
  for (py::ssize_t j = 0; j < joints; ++j) {
    Joint joint;
    joint.name = names[static_cast<std::size_t>(j)];
    joint.parent = static_cast<int>(std::clamp<std::int64_t>(parent_view(j), -2, std::numeric_limits<int>::max()));
    joint.offset = Vec3(offset_view(j, 0), offset_view(j, 1), offset_view(j, 2));
    if (joint.parent < 0 && translated && j == 0) joint.channels = {Channel::tx, Channel::ty, Channel::tz};
    for (char a : axes) joint.channels.push_back(a == 'x' ? Channel::rx : a == 'y' ? Channel::ry : Channel::rz);
    clip.skeleton.joints.push_back(std::move(joint));
  }
  clip.motion = Motion(static_cast<int>(frames), static_cast<int>(joints), fps, translated ? std::vector<int>{0} : std::vector<int>{});
  const auto rotation_view = rotation_array.unchecked<3>();
  for (py::ssize_t f = 0; f < frames; ++f)
    for (py::ssize_t j = 0; j < joints; ++j) {
      const double a = rotation_view(f, j, 0), b = rotation_view(f, j, 1), c = rotation_view(f, j, 2), d = rotation_view(f, j, 3);
      Quat q = first ? Quat(a, b, c, d) : Quat(d, a, b, c);
      // Network outputs are rarely exactly unit: scaled to unit, as any rotation reader does;
      // a zero or non-finite quaternion stays as it is and validation names it.
      const double norm = q.norm();
      if (std::isfinite(norm) && norm > 1e-12) q.coeffs() /= norm;
      clip.motion.rotation(static_cast<int>(f), static_cast<int>(j)) = q;
    }
  if (translated) {
    auto root = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(root_translation_array);
    if (!root || root.ndim() != 2 || root.shape(0) != frames || root.shape(1) != 3)
      throw Error(ErrorCode::usage, "root_translation must have shape (frames, 3) = (" + std::to_string(frames) + ", 3)");
    const auto view = root.unchecked<2>();
    for (py::ssize_t f = 0; f < frames; ++f) clip.motion.translation(static_cast<int>(f), 0) = Vec3(view(f, 0), view(f, 1), view(f, 2));
  }
  validate(clip, "the arrays given to Clip.from_arrays");
  return clip;
}

Clip slice(const Clip& clip, const py::slice& range) {
  py::ssize_t start = 0, stop = 0, step = 0, length = 0;
  if (!range.compute(clip.motion.frame_count(), &start, &stop, &step, &length)) throw py::error_already_set();
  if (step != 1)
    throw Error(ErrorCode::usage, "a clip slices by frame with step 1; for another rate use clip.apply(\"resample\", fps=...)");
  Clip out;
  out.skeleton = clip.skeleton;
  out.metadata = clip.metadata;
  out.motion = clip.motion.slice(static_cast<int>(start), static_cast<int>(std::max(start, stop)));
  if (!clip.contacts.empty()) out.contacts = clip.contacts.slice(static_cast<int>(start), static_cast<int>(std::max(start, stop)));
  if (!clip.markers.empty()) out.markers = clip.markers.slice(static_cast<int>(start), static_cast<int>(std::max(start, stop)));
  return out;
}

// Progress lines of a task ("\r"-refreshed or one per line) to a Python callable.
class LineCallback : public std::streambuf {
 public:
  explicit LineCallback(py::object callback) : callback_(std::move(callback)) {}
  ~LineCallback() override { flush_line(); }

 protected:
  int overflow(int c) override {
    if (c == traits_type::eof()) return 0;
    if (c == '\n' || c == '\r')
      flush_line();
    else
      line_ += static_cast<char>(c);
    return c;
  }

 private:
  void flush_line() {
    const auto first = line_.find_first_not_of(' ');
    if (first == std::string::npos || callback_.is_none()) {
      line_.clear();
      return;
    }
    std::string text = line_.substr(first);
    text.erase(text.find_last_not_of(' ') + 1);
    line_.clear();
    py::gil_scoped_acquire acquire;
    callback_(text);
  }
  py::object callback_;
  std::string line_;
};

std::vector<std::filesystem::path> paths_of(const py::object& data) {
  std::vector<std::filesystem::path> out;
  if (data.is_none()) return out;
  if (py::isinstance<py::str>(data) || py::hasattr(data, "__fspath__")) return {path_text(data)};
  for (auto item : data) out.emplace_back(path_text(item));
  return out;
}

// A task's structured progress to a Python callable (stage, done, total, summary), and its
// result kept: Python reads these, not the lines the task prints.
class StepObserver : public TaskObserver {
 public:
  explicit StepObserver(py::object steps) : steps_(std::move(steps)) {}
  void progress(std::string_view stage, long done, long total, std::string_view summary) override {
    if (steps_.is_none()) return;
    py::gil_scoped_acquire acquire;
    steps_(std::string(stage), done, total, std::string(summary));
  }
  void result(std::string_view json) override { result_ = json; }
  const std::optional<std::string>& result_json() const { return result_; }

 private:
  py::object steps_;
  std::optional<std::string> result_;
};

// Runs a synthesizer's task (train, eval, ...) as the CLI does: `progress` gets its printed
// lines, `steps` its structured progress; returns (printed text, result JSON or None).
py::tuple run_task(const std::string& synthesizer, const std::string& task, const py::object& data, const py::object& output,
                   const py::object& progress, const py::object& steps, const py::kwargs& kwargs) {
  const Synthesizer& s = registry().synthesizer(synthesizer);
  const OptionValues options = options_of(kwargs);  // an unknown task or option is refused by the registry
  InputSpec inputs;
  for (const auto& p : paths_of(data)) inputs.paths.push_back(p.string());
  const std::filesystem::path out_path = output.is_none() ? std::filesystem::path() : std::filesystem::path(path_text(output));
  std::ostringstream out;
  Collected diagnostics;
  StepObserver observer(steps);
  {
    LineCallback lines(progress);
    std::ostream progress_stream(&lines);
    py::gil_scoped_release release;
    registry().run_task(s, task, inputs, out_path, options, diagnostics, out, progress_stream, &observer);
  }
  diagnostics.report();
  return py::make_tuple(out.str(), observer.result_json() ? py::object(py::str(*observer.result_json())) : py::object(py::none()));
}

std::vector<Clip> synth(const std::string& name, int frames, int count, std::uint64_t seed, const Clip* prime, const Clip* target,
                        const py::kwargs& kwargs) {
  const Synthesizer& s = registry().synthesizer(name);
  const OptionValues options = options_of(kwargs);
  Collected diagnostics;
  std::vector<Clip> clips;
  {
    py::gil_scoped_release release;
    if (target && !prime) throw Error(ErrorCode::usage, "target needs prime: the motion the transition starts from");
    clips = registry().synthesize(s, frames, count, seed, options, diagnostics, prime, target);
  }
  diagnostics.report();
  return clips;
}

py::array features(const Clip& clip, const std::string& map) {
  Collected diagnostics;
  std::vector<double> values;
  int frames = 0;
  {
    py::gil_scoped_release release;
    const vrnn::RigMotion rig = vrnn::to_rig(clip, map);
    frames = rig.frames();
    values = vrnn::compute_features(rig);
  }
  diagnostics.report();
  py::array_t<double> out({static_cast<py::ssize_t>(frames), static_cast<py::ssize_t>(vrnn::feature_dims)});
  std::copy(values.begin(), values.end(), out.mutable_data());
  return out;
}

// Pickling (multiprocessing, Dask): the whole clip as plain values and bytes, exactly.
py::tuple clip_state(const Clip& c) {
  py::list joints;
  for (const Joint& j : c.skeleton.joints) {
    std::vector<int> channels;
    for (Channel ch : j.channels) channels.push_back(static_cast<int>(ch));
    const Quat& f = j.channel_frame;
    py::object end = j.end_site ? py::object(py::make_tuple(j.end_site->x(), j.end_site->y(), j.end_site->z())) : py::object(py::none());
    joints.append(py::make_tuple(j.name, j.parent, py::make_tuple(j.offset.x(), j.offset.y(), j.offset.z()), channels,
                                 static_cast<int>(j.composition), py::make_tuple(f.x(), f.y(), f.z(), f.w()), end));
  }
  const Motion& m = c.motion;
  const py::bytes rotations(reinterpret_cast<const char*>(m.rotations().data()), m.rotations().size() * sizeof(Quat));
  const py::bytes translations(reinterpret_cast<const char*>(m.translations().data()), m.translations().size() * sizeof(Vec3));
  const Metadata& d = c.metadata;
  py::tuple metadata = py::make_tuple(d.source_path, d.source_format, d.name, d.metres_per_unit, d.unit_name, d.unit_guessed,
                                      static_cast<int>(d.up), d.properties);
  const py::bytes contact_flags(reinterpret_cast<const char*>(c.contacts.flags.data()), c.contacts.flags.size());
  const py::bytes marker_positions(reinterpret_cast<const char*>(c.markers.positions.data()), c.markers.positions.size() * sizeof(Vec3));
  return py::make_tuple(1, joints, m.frame_rate, m.frame_count(), m.translated_joints(), rotations, translations, metadata,
                        py::make_tuple(c.contacts.joints, contact_flags),
                        py::make_tuple(c.markers.names, c.markers.descriptions, marker_positions));
}

Clip clip_from_state(const py::tuple& state) {
  // Version 1 pickles have 8 fields; contacts came as a ninth, markers as a tenth.
  if (state.size() < 8 || state.size() > 10 || state[0].cast<int>() != 1)
    throw Error(ErrorCode::usage, "not a pickled mtk.Clip of this version");
  Clip c;
  for (auto item : state[1].cast<py::list>()) {
    const auto t = item.cast<py::tuple>();
    Joint j;
    j.name = t[0].cast<std::string>();
    j.parent = t[1].cast<int>();
    const auto o = t[2].cast<std::array<double, 3>>();
    j.offset = Vec3(o[0], o[1], o[2]);
    for (int ch : t[3].cast<std::vector<int>>()) {
      if (ch < 0 || ch > static_cast<int>(Channel::length)) throw Error(ErrorCode::usage, "a pickled mtk.Clip with an unknown channel");
      j.channels.push_back(static_cast<Channel>(ch));
    }
    const int composition = t[4].cast<int>();
    if (composition != 0 && composition != 1) throw Error(ErrorCode::usage, "a pickled mtk.Clip with an unknown rotation composition");
    j.composition = static_cast<RotationComposition>(composition);
    const auto f = t[5].cast<std::array<double, 4>>();
    j.channel_frame = Quat(f[3], f[0], f[1], f[2]);
    if (!t[6].is_none()) {
      const auto e = t[6].cast<std::array<double, 3>>();
      j.end_site = Vec3(e[0], e[1], e[2]);
    }
    c.skeleton.joints.push_back(std::move(j));
  }
  // The arrays must hold what the shape says before the motion is allocated: a state is
  // bytes from anywhere (a crafted one claimed 2,000,000 frames and took 2.8 GB first).
  const int frames = state[3].cast<int>();
  const std::vector<int> translated = state[4].cast<std::vector<int>>();
  const py::bytes rotation_bytes = state[5].cast<py::bytes>(), translation_bytes = state[6].cast<py::bytes>();
  const auto rotation_size = static_cast<double>(PyBytes_Size(rotation_bytes.ptr())),
             translation_size = static_cast<double>(PyBytes_Size(translation_bytes.ptr()));
  if (frames < 0 || rotation_size != static_cast<double>(frames) * c.skeleton.size() * static_cast<double>(sizeof(Quat)) ||
      translation_size != static_cast<double>(frames) * static_cast<double>(translated.size()) * static_cast<double>(sizeof(Vec3)))
    throw Error(ErrorCode::usage, "a pickled mtk.Clip whose arrays do not match its shape");
  for (std::size_t t = 0; t < translated.size(); ++t)
    if (translated[t] < 0 || translated[t] >= c.skeleton.size() || (t > 0 && translated[t] <= translated[t - 1]))
      throw Error(ErrorCode::usage, "a pickled mtk.Clip whose translated joints are out of range or order");
  c.motion = Motion(frames, c.skeleton.size(), state[2].cast<double>(), translated);
  const std::string_view rotations(PyBytes_AsString(rotation_bytes.ptr()), static_cast<std::size_t>(rotation_size)),
      translations(PyBytes_AsString(translation_bytes.ptr()), static_cast<std::size_t>(translation_size));
  std::memcpy(static_cast<void*>(c.motion.rotations().data()), rotations.data(), rotations.size());
  std::memcpy(static_cast<void*>(c.motion.translations().data()), translations.data(), translations.size());
  const auto d = state[7].cast<py::tuple>();
  c.metadata.source_path = d[0].cast<std::string>();
  c.metadata.source_format = d[1].cast<std::string>();
  c.metadata.name = d[2].cast<std::string>();
  c.metadata.metres_per_unit = d[3].cast<double>();
  c.metadata.unit_name = d[4].cast<std::string>();
  c.metadata.unit_guessed = d[5].cast<bool>();
  c.metadata.up = d[6].cast<int>() == static_cast<int>(UpAxis::z) ? UpAxis::z : UpAxis::y;
  c.metadata.properties = d[7].cast<std::vector<std::pair<std::string, std::string>>>();
  if (state.size() >= 9) {
    const auto contact = state[8].cast<py::tuple>();
    c.contacts.joints = contact[0].cast<std::vector<std::string>>();
    const std::string flags = contact[1].cast<std::string>();
    c.contacts.flags.assign(flags.begin(), flags.end());
  }
  if (state.size() == 10) {
    const auto markers = state[9].cast<py::tuple>();
    c.markers.names = markers[0].cast<std::vector<std::string>>();
    c.markers.descriptions = markers[1].cast<std::vector<std::string>>();
    const py::bytes position_bytes = markers[2].cast<py::bytes>();
    const auto size = static_cast<std::size_t>(PyBytes_Size(position_bytes.ptr()));
    if (size != static_cast<std::size_t>(frames) * c.markers.count() * sizeof(Vec3))
      throw Error(ErrorCode::usage, "a pickled mtk.Clip whose marker array does not match its shape");
    c.markers.positions.resize(size / sizeof(Vec3));
    std::memcpy(static_cast<void*>(c.markers.positions.data()), PyBytes_AsString(position_bytes.ptr()), size);
  }
  validate(c, "a pickled mtk.Clip");
  return c;
}

}  // namespace

// Messages are the CLI's; in Python the advice names keywords: format= for --from, KEY=
// for --opt KEY= (in./out. prefixes dropped: each call has one side).
std::string python_wording(std::string message) {
  auto replace_all = [&](const std::string& from, const std::string& to) {
    for (std::size_t at = message.find(from); at != std::string::npos; at = message.find(from, at + to.size()))
      message.replace(at, from.size(), to);
  };
  replace_all("--from assimp", "format=\"assimp\"");
  replace_all("--from", "format=");
  replace_all("--opt in.", "");
  replace_all("--opt out.", "");
  replace_all("--opt ", "");
  return message;
}

void translate_errors(py::module_& m) {
  static py::exception<Error> base(m, "Error", PyExc_RuntimeError);
  static py::object usage = py::reinterpret_steal<py::object>(PyErr_NewException("mtk._mtk.UsageError", base.ptr(), nullptr));
  static py::object bad_input = py::reinterpret_steal<py::object>(PyErr_NewException("mtk._mtk.BadInputError", base.ptr(), nullptr));
  // A file that cannot be read or written: an mtk.Error and an OSError (what Python code
  // catches for files), named FileError so that `from mtk import *` shadows no builtin.
  static py::tuple io_bases = py::make_tuple(base, py::handle(PyExc_OSError));
  static py::object io = py::reinterpret_steal<py::object>(PyErr_NewException("mtk._mtk.FileError", io_bases.ptr(), nullptr));
  static py::object unsupported = py::reinterpret_steal<py::object>(PyErr_NewException("mtk._mtk.UnsupportedError", base.ptr(), nullptr));
  m.attr("UsageError") = usage;
  m.attr("BadInputError") = bad_input;
  m.attr("FileError") = io;
  m.attr("IOError") = io;  // deprecated name (mtk 0.1), the same class
  m.attr("UnsupportedError") = unsupported;
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      PyObject* type = base.ptr();
      switch (e.code()) {
        case ErrorCode::usage:
          type = usage.ptr();
          break;
        case ErrorCode::bad_input:
          type = bad_input.ptr();
          break;
        case ErrorCode::io:
          type = io.ptr();
          break;
        case ErrorCode::unsupported:
          type = unsupported.ptr();
          break;
        default:
          break;
      }
      // Messages quote file contents (names, bytes), which need not be UTF-8: Python gets
      // them as valid text, never a UnicodeDecodeError in place of the error.
      py::object error = py::reinterpret_borrow<py::object>(type)(python_wording(valid_utf8(e.what())));
      error.attr("code") = to_string(e.code());
      error.attr("file") = e.where().file.empty() ? py::object(py::none()) : py::object(py::str(valid_utf8(e.where().file)));
      error.attr("line") = e.where().line > 0 ? py::object(py::int_(e.where().line)) : py::object(py::none());
      error.attr("column") = e.where().column > 0 ? py::object(py::int_(e.where().column)) : py::object(py::none());
      PyErr_SetObject(type, error.ptr());
    }
  });
}

}  // namespace mtk::python

PYBIND11_MODULE(_mtk, m) {
  using namespace mtk;
  using namespace mtk::python;
  m.doc() = "mtk's C++ core: the registry of formats, filters and synthesizers, and clips as arrays";
  m.attr("__version__") = MTK_VERSION;
  translate_errors(m);
  registry();  // plugins load at import, so a refused outside plugin shows at once

  py::class_<Clip>(m, "Clip", "A skeleton, its motion and what the file said about them (units, up axis, source).")
      .def_static("from_arrays", &from_arrays, "joint_names"_a, "parents"_a, "offsets"_a, "rotations"_a, "root_translation"_a = py::none(),
                  "fps"_a = 30.0, "order"_a = "xyzw", "rotation_order"_a = "zxy", "metres_per_unit"_a = 1.0, "up"_a = "y", "name"_a = "",
                  "A clip from arrays: joint names, parents (-1 for the root, parents first), rest offsets (J, 3), local rotations "
                  "(F, J, 4) as quaternions in `order`, the root's translation (F, 3) or None. rotation_order is the Euler channel "
                  "order formats like BVH write, outermost first. Quaternions are scaled to unit length.")
      .def_property(
          "fps", [](const Clip& c) { return c.motion.frame_rate; },
          [](Clip& c, double fps) {
            if (!(fps > 0) || !std::isfinite(fps)) throw Error(ErrorCode::usage, "fps must be positive and finite");
            c.motion.frame_rate = fps;
          })
      .def_property_readonly("frames", [](const Clip& c) { return c.motion.frame_count(); })
      .def_property_readonly(
          "duration", [](const Clip& c) { return c.motion.duration(); }, "seconds from the first frame to the last")
      .def_property_readonly("joint_names",
                             [](const Clip& c) {
                               std::vector<std::string> names;
                               for (const Joint& j : c.skeleton.joints) names.push_back(j.name);
                               return names;
                             })
      .def_property_readonly("parents", &parents, "parent index per joint, -1 for a root (a new int32 array)")
      .def_property_readonly("offsets", &offsets, "rest offset of each joint from its parent, (J, 3) (a new array)")
      .def_property_readonly(
          "channels",
          [](const Clip& c) {
            std::vector<std::vector<std::string>> out;
            for (const Joint& j : c.skeleton.joints) {
              auto& names = out.emplace_back();
              for (Channel ch : j.channels) names.push_back(to_string(ch));
            }
            return out;
          },
          "each joint's channels as the file listed them (tx, ty, tz, rx, ry, rz)")
      .def_property_readonly("name", [](const Clip& c) { return c.metadata.name; })
      .def_property_readonly("source_path", [](const Clip& c) { return c.metadata.source_path; })
      .def_property_readonly("source_format", [](const Clip& c) { return c.metadata.source_format; })
      .def_property_readonly(
          "metres_per_unit", [](const Clip& c) { return c.metadata.metres_per_unit; }, "length unit of offsets, translations and positions")
      .def_property_readonly("unit", [](const Clip& c) { return c.metadata.unit_name; })
      .def_property_readonly("up", [](const Clip& c) { return std::string(c.metadata.up == UpAxis::z ? "z" : "y"); })
      .def_property_readonly("properties", [](const Clip& c) { return c.metadata.properties; })
      .def("joint_index",
           [](const Clip& c, const std::string& name) {
             const int j = c.skeleton.find(name);
             if (j < 0) throw py::key_error("no joint named " + name);
             return j;
           })
      .def_property_readonly("contacts", &contacts,
                             "foot contacts after clip.apply(\"contacts\"): bool (frames, K), True where contact_joints[k] touches "
                             "the ground; (frames, 0) before (a new array)")
      .def_property_readonly(
          "contact_joints", [](const Clip& c) { return c.contacts.joints; }, "the joints `contacts` has a column for")
      .def_property_readonly("markers", &markers,
                             "markers (C3D): float64 (frames, M, 3) in the clip's unit and axes, NaN where a marker was not seen; "
                             "(frames, 0, 3) when the clip has none (a new array)")
      .def_property_readonly(
          "marker_names", [](const Clip& c) { return c.markers.names; }, "the names of `markers`, in order")
      .def("positions", &positions, "world joint positions, (frames, joints, 3) float64, in the clip's unit (a new array)")
      .def("rotations", &rotations, "space"_a = "local", "order"_a = "xyzw",
           "joint rotations as quaternions, (frames, joints, 4): local (to the parent) or world; order \"xyzw\" (scalar last) "
           "or \"wxyz\". Local xyzw is a read-only view of the clip's memory, no copy; the others are new arrays.")
      .def("root_translation", &root_translation,
           "the root's local translation per frame, (frames, 3): a read-only view when the root's translation is animated, "
           "else its rest offset repeated (a new array)")
      .def(
          "apply",
          [](const Clip& c, const std::string& filter, const py::kwargs& kwargs) { return filtered(c, filter_chain({filter}, kwargs)); },
          "filter"_a, "a new clip through one filter: apply(\"resample\", fps=30) or apply(\"lowpass:cutoff=6\")")
      .def(
          "apply", [](const Clip& c, const std::vector<std::string>& chain) { return filtered(c, filter_chain(chain, py::dict())); },
          "chain"_a, "a new clip through a chain of filters: apply([\"resample:fps=30\", \"lowpass:cutoff=6\"])")
      .def("copy", [](const Clip& c) { return Clip(c); })
      .def(py::pickle(&clip_state, &clip_from_state))
      // Every pickle protocol, copy.copy and copy.deepcopy: protocols 0 and 1 (and a plain
      // __reduce__) went through copyreg, which builds the object without pybind11 and
      // aborted the interpreter.
      .def("__reduce__",
           [](const Clip& c) { return py::make_tuple(py::module_::import("mtk").attr("_restore_clip"), py::make_tuple(clip_state(c))); })
      .def("__len__", [](const Clip& c) { return c.motion.frame_count(); })
      .def("__getitem__", &slice, "frames [start:stop] as a new clip")
      .def("__repr__", [](const Clip& c) {
        char text[256];
        const std::string markers = c.markers.empty() ? std::string() : ", " + std::to_string(c.markers.count()) + " markers";
        std::snprintf(text, sizeof text, "<mtk.Clip %s: %d joints%s, %d frames at %g fps, %s>",
                      c.metadata.name.empty() ? "(unnamed)" : printable(c.metadata.name).c_str(), c.skeleton.size(), markers.c_str(),
                      c.motion.frame_count(), c.motion.frame_rate, c.metadata.unit_name.c_str());
        return std::string(text);
      });

  m.def("_clip_from_state", &clip_from_state, "state"_a, "a clip from Clip.__reduce__'s state (pickle)");
  m.def("read", &read_clip, "path"_a, "skeleton"_a = py::none(), "format"_a = "",
        "Read a motion file with the importer its extension (or its content, or `format`) picks; keyword options are the "
        "importer's own (mtk.plugins()). skeleton: the ASF of an AMC file.");
  m.def("_read_bytes", &read_bytes, "data"_a, "name"_a, "format"_a = "",
        "a clip from a file's bytes in memory (what Clip.from_positions calls)");
  m.def("write", &write_clip, "clip"_a, "path"_a, "format"_a = "",
        "Write a clip with the exporter the extension (or `format`) picks, atomically.");
  m.def("convert", &convert, "source"_a, "output"_a, "filters"_a = std::vector<std::string>{}, "skeleton"_a = py::none(),
        "from_format"_a = "", "to_format"_a = "",
        "Read, filter and write in one call, as `mtk convert` does; keyword options go to the importer or exporter that declares them.");
  m.def(
      "motion_files",
      [](const py::object& root, const std::string& from) {
        const std::string folder = path_text(root);
        py::gil_scoped_release release;
        std::vector<std::string> out;
        for (const auto& p : motion_files(registry(), folder, from)) out.push_back(p.string());
        return out;
      },
      "root"_a, "from_format"_a = "", "the motion files under a folder, sorted: what `mtk convert DIR OUT` converts");
  m.def("plugins", &plugin_list, "every plugin: name, kind, description, extensions, options (name, type, default, help, choices)");
  m.def(
      "load_plugins",
      [](const std::string& path) {
        std::vector<std::string> refused;
        for (const auto& failure : registry().load(path)) refused.push_back(failure.to_string());
        return refused;
      },
      "path"_a, "load an outside plugin library (or a folder of them); returns the refusals");
  m.def("synth", &synth, "synthesizer"_a, "frames"_a = 128, "count"_a = 1, "seed"_a = 0, "prime"_a = nullptr, "target"_a = nullptr,
        "New clips from a synthesizer; keyword options are its own (model, smooth, temperature...).");
  m.def("features", &features, "clip"_a, "map"_a = "auto", "the VRNN's 58 features per frame (30 fps), (frames, 58) float64");
  m.def(
      "feature_names", [] { return vrnn::feature_names(); }, "the 58 feature columns' names");
  m.def("run_task", &run_task, "synthesizer"_a, "task"_a, "data"_a = py::none(), "output"_a = py::none(), "progress"_a = py::none(),
        "steps"_a = py::none(),
        "Run a synthesizer's task (train, eval, ...) as the CLI does; progress(line) gets its printed lines, steps(stage, done, "
        "total, summary) its progress; returns (printed text, result JSON or None).");
}
