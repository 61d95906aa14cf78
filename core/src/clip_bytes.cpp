#include <mtk/detail/clip_bytes.hpp>
#include <mtk/error.hpp>

#include <cstdint>
#include <cstring>
#include <limits>

namespace mtk {

namespace {

constexpr std::string_view clip_magic = "mtkclip1";

class Writer {
 public:
  void raw(const void* data, std::size_t size) { out_.append(static_cast<const char*>(data), size); }
  void u8(unsigned v) { out_.push_back(static_cast<char>(v)); }
  void u32(std::uint32_t v) { raw(&v, 4); }
  void i32(std::int32_t v) { raw(&v, 4); }
  void f64(double v) { raw(&v, 8); }
  void text(const std::string& s) {
    u32(static_cast<std::uint32_t>(s.size()));
    raw(s.data(), s.size());
  }
  std::string take() { return std::move(out_); }

 private:
  std::string out_;
};

class Reader {
 public:
  Reader(std::string_view bytes, const std::string& what) : bytes_(bytes), what_(what) {}
  [[noreturn]] void fail(const std::string& why) const {
    throw Error(ErrorCode::bad_input, "not an encoded clip: " + why + " (at byte " + std::to_string(at_) + ")", SourceLocation{what_});
  }
  std::string_view take(std::size_t size) {
    if (size > bytes_.size() - at_) fail("it ends early");
    std::string_view out = bytes_.substr(at_, size);
    at_ += size;
    return out;
  }
  unsigned u8() { return static_cast<unsigned char>(take(1)[0]); }
  std::uint32_t u32() {
    std::uint32_t v;
    std::memcpy(&v, take(4).data(), 4);
    return v;
  }
  std::int32_t i32() {
    std::int32_t v;
    std::memcpy(&v, take(4).data(), 4);
    return v;
  }
  double f64() {
    double v;
    std::memcpy(&v, take(8).data(), 8);
    return v;
  }
  std::string text() { return std::string(take(u32())); }
  // A count of items of at least `item_bytes` each, checked against what is left.
  std::size_t count(std::size_t item_bytes) {
    const std::uint32_t n = u32();
    if (item_bytes > 0 && n > (bytes_.size() - at_) / item_bytes)
      fail("a count of " + std::to_string(n) + " more than the bytes left hold");
    return n;
  }
  std::size_t at() const { return at_; }

 private:
  std::string_view bytes_;
  const std::string& what_;
  std::size_t at_ = 0;
};

void vec3(Writer& w, const Vec3& v) {
  w.f64(v.x());
  w.f64(v.y());
  w.f64(v.z());
}
Vec3 vec3(Reader& r) {
  const double x = r.f64(), y = r.f64(), z = r.f64();
  return Vec3(x, y, z);
}

}  // namespace

std::string encode_clip(const Clip& clip) {
  Writer w;
  w.raw(clip_magic.data(), clip_magic.size());
  w.u32(static_cast<std::uint32_t>(clip.skeleton.joints.size()));
  for (const Joint& j : clip.skeleton.joints) {
    w.text(j.name);
    w.i32(j.parent);
    vec3(w, j.offset);
    w.u32(static_cast<std::uint32_t>(j.channels.size()));
    for (Channel c : j.channels) w.u8(static_cast<unsigned>(c));
    w.u8(static_cast<unsigned>(j.composition));
    for (double c : {j.channel_frame.w(), j.channel_frame.x(), j.channel_frame.y(), j.channel_frame.z()}) w.f64(c);
    w.u8(j.end_site ? 1 : 0);
    if (j.end_site) vec3(w, *j.end_site);
  }
  const Motion& m = clip.motion;
  w.f64(m.frame_rate);
  w.u32(static_cast<std::uint32_t>(m.frame_count()));
  w.u32(static_cast<std::uint32_t>(m.translated_joints().size()));
  for (int j : m.translated_joints()) w.i32(j);
  for (const Quat& q : m.rotations())
    for (double c : {q.w(), q.x(), q.y(), q.z()}) w.f64(c);
  for (const Vec3& t : m.translations()) vec3(w, t);
  const Metadata& d = clip.metadata;
  w.text(d.source_path);
  w.text(d.source_format);
  w.text(d.name);
  w.f64(d.metres_per_unit);
  w.text(d.unit_name);
  w.u8(d.unit_guessed ? 1 : 0);
  w.u8(static_cast<unsigned>(d.up));
  w.u32(static_cast<std::uint32_t>(d.properties.size()));
  for (const auto& [key, value] : d.properties) {
    w.text(key);
    w.text(value);
  }
  w.u32(static_cast<std::uint32_t>(clip.contacts.joints.size()));
  for (const std::string& name : clip.contacts.joints) w.text(name);
  w.u32(static_cast<std::uint32_t>(clip.contacts.flags.size()));
  w.raw(clip.contacts.flags.data(), clip.contacts.flags.size());
  const Markers& markers = clip.markers;
  w.u32(static_cast<std::uint32_t>(markers.count()));
  for (const std::string& name : markers.names) w.text(name);
  w.u32(static_cast<std::uint32_t>(markers.descriptions.size()));
  for (const std::string& text : markers.descriptions) w.text(text);
  w.u32(static_cast<std::uint32_t>(markers.positions.size()));
  for (const Vec3& p : markers.positions) vec3(w, p);
  return w.take();
}

Clip decode_clip(std::string_view bytes, const std::string& what) {
  Reader r(bytes, what);
  if (r.take(clip_magic.size()) != clip_magic) r.fail("no header");
  Clip clip;
  const std::size_t joints = r.count(4 + 4 + 24 + 4 + 1 + 32 + 1);
  clip.skeleton.joints.reserve(joints);
  for (std::size_t j = 0; j < joints; ++j) {
    Joint joint;
    joint.name = r.text();
    joint.parent = r.i32();
    joint.offset = vec3(r);
    const std::size_t channels = r.count(1);
    for (std::size_t c = 0; c < channels; ++c) {
      const unsigned v = r.u8();
      if (v > static_cast<unsigned>(Channel::length)) r.fail("an unknown channel");
      joint.channels.push_back(static_cast<Channel>(v));
    }
    const unsigned composition = r.u8();
    if (composition > 1) r.fail("an unknown rotation composition");
    joint.composition = static_cast<RotationComposition>(composition);
    const double w = r.f64(), x = r.f64(), y = r.f64(), z = r.f64();
    joint.channel_frame = Quat(w, x, y, z);
    if (r.u8()) joint.end_site = vec3(r);
    clip.skeleton.joints.push_back(std::move(joint));
  }
  const double fps = r.f64();
  const std::uint32_t frames = r.u32();
  const std::size_t translated_count = r.count(4);
  std::vector<int> translated(translated_count);
  for (int& j : translated) {
    j = r.i32();
    if (j < 0 || static_cast<std::size_t>(j) >= joints || (&j != translated.data() && j <= *(&j - 1)))
      r.fail("translated joints out of order or range");
  }
  // Both arrays must be in the bytes before the motion is allocated.
  const double needed = static_cast<double>(frames) * (static_cast<double>(joints) * 32.0 + static_cast<double>(translated_count) * 24.0);
  if (frames > static_cast<std::uint32_t>(std::numeric_limits<int>::max()) || needed > static_cast<double>(bytes.size() - r.at()))
    r.fail(std::to_string(frames) + " frames that the bytes left do not hold");
  clip.motion = Motion(static_cast<int>(frames), static_cast<int>(joints), fps, std::move(translated));
  for (Quat& q : clip.motion.rotations()) {
    const double w = r.f64(), x = r.f64(), y = r.f64(), z = r.f64();
    q = Quat(w, x, y, z);
  }
  for (Vec3& t : clip.motion.translations()) t = vec3(r);
  Metadata& d = clip.metadata;
  d.source_path = r.text();
  d.source_format = r.text();
  d.name = r.text();
  d.metres_per_unit = r.f64();
  d.unit_name = r.text();
  d.unit_guessed = r.u8() != 0;
  d.up = r.u8() == static_cast<unsigned>(UpAxis::z) ? UpAxis::z : UpAxis::y;
  const std::size_t properties = r.count(8);
  for (std::size_t p = 0; p < properties; ++p) {
    std::string key = r.text();
    d.properties.emplace_back(std::move(key), r.text());
  }
  const std::size_t contact_joints = r.count(4);
  for (std::size_t k = 0; k < contact_joints; ++k) clip.contacts.joints.push_back(r.text());
  const std::size_t flags = r.count(1);
  const std::string_view flag_bytes = r.take(flags);
  clip.contacts.flags.assign(flag_bytes.begin(), flag_bytes.end());
  Markers& markers = clip.markers;
  for (std::size_t k = r.count(4); k > 0; --k) markers.names.push_back(r.text());
  for (std::size_t k = r.count(4); k > 0; --k) markers.descriptions.push_back(r.text());
  markers.positions.resize(r.count(24));
  for (Vec3& p : markers.positions) p = vec3(r);
  if (r.at() != bytes.size()) r.fail("bytes after its end");
  validate(clip, what);
  return clip;
}

std::string encode_diagnostics(const CollectedDiagnostics& diagnostics) {
  Writer w;
  w.u32(static_cast<std::uint32_t>(diagnostics.warnings.size()));
  for (const std::string& s : diagnostics.warnings) w.text(s);
  w.u32(static_cast<std::uint32_t>(diagnostics.notes.size()));
  for (const std::string& s : diagnostics.notes) w.text(s);
  return w.take();
}

std::size_t replay_diagnostics(std::string_view bytes, Diagnostics& out, const std::string& what) {
  Reader r(bytes, what);
  for (std::size_t n = r.count(4); n > 0; --n) out.warning(r.text());
  for (std::size_t n = r.count(4); n > 0; --n) out.note(r.text());
  return r.at();
}

}  // namespace mtk
