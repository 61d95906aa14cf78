#include "test_support.hpp"

#include <mtk/plugin/builtins.hpp>

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace mtk::test {

fs::path sample(const std::string& name) { return fs::path(MTK_SOURCE_DIR) / "examples" / "data" / name; }

std::optional<fs::path> shared_data() {
  fs::path p(MTK_SHARED_DATA);
  std::error_code ec;
  if (fs::is_directory(p, ec)) return fs::canonical(p);
  return std::nullopt;
}

const Registry& registry() {
  static Registry* r = [] {
    auto* reg = new Registry();
    register_builtin_plugins(*reg);
    return reg;
  }();
  return *r;
}

Clip import_text(const std::string& text, const std::string& name, const OptionValues& options, std::vector<std::string>* warnings) {
  InputSource source = InputSource::from_memory(text, name);
  CollectedDiagnostics diagnostics;
  Clip clip = registry().read(registry().importer_for(source), source, options, diagnostics);
  if (warnings) *warnings = diagnostics.warnings;
  return clip;
}

Clip import_path(const fs::path& path, const OptionValues& options, std::vector<std::string>* warnings) {
  CollectedDiagnostics diagnostics;
  Clip clip = registry().import_file(path, "", options, diagnostics);
  if (warnings) *warnings = diagnostics.warnings;
  return clip;
}

Clip import_path_from(const fs::path& path, const std::string& from) {
  CollectedDiagnostics diagnostics;
  return registry().import_file(path, from, {}, diagnostics);
}

std::string export_text(const Clip& clip, const std::string& exporter, const OptionValues& options, std::vector<std::string>* warnings) {
  MemoryOutputSink sink("out." + exporter);
  CollectedDiagnostics diagnostics;
  registry().write(registry().exporter_for("", exporter), clip, sink, options, diagnostics);
  if (warnings) *warnings = diagnostics.warnings;
  return sink.text();
}

fs::path export_path(const Clip& clip, const fs::path& path, const OptionValues& options) {
  CollectedDiagnostics diagnostics;
  registry().export_file(clip, path, "", options, diagnostics);
  return path;
}

Error error_of(const std::function<void()>& body) {
  try {
    body();
  } catch (const Error& e) {
    return e;
  }
  ADD_FAILURE() << "expected an mtk::Error, none was thrown";
  return Error(ErrorCode::internal, "no error thrown");
}

std::string quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

RunResult run_command(const std::string& command) {
  fs::path dir = temp_dir();
  fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  int raw = std::system((command + " >" + quote(out.string()) + " 2>" + quote(err.string()) + " </dev/null").c_str());
  RunResult r;
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
  r.out = read_file(out);
  r.err = read_file(err);
  return r;
}

RunResult run_mtk(const std::vector<std::string>& args, const std::string& environment) {
  std::string command = environment + (environment.empty() ? "" : " ") + quote(MTK_BINARY);
  for (const auto& a : args) command += " " + quote(a);
  return run_command(command);
}

bool have_tool(const std::string& name) { return std::system(("command -v " + quote(name) + " >/dev/null 2>&1").c_str()) == 0; }

BlenderReport blender_report(const fs::path& file, const std::vector<int>& frames) {
  const fs::path script = fs::path(MTK_SOURCE_DIR) / "tests" / "tools" / "blender_check.py";
  std::string command = "cd " + quote(temp_dir().string()) + " && blender -b --factory-startup --python " + quote(script.string()) +
                        " -- " + quote(file.string());
  for (int f : frames) command += " " + std::to_string(f);
  const RunResult run = run_command(command);
  BlenderReport report{std::string(), run.out + run.err};
  const std::string prefix = "MTK_BLENDER ";
  const std::size_t at = run.out.find(prefix);
  if (at != std::string::npos) report.json = run.out.substr(at + prefix.size(), run.out.find('\n', at) - at - prefix.size());
  return report;
}

fs::path temp_dir() {
  static int counter = 0;
  static fs::path root = [] {
    fs::path r = fs::temp_directory_path() / ("mtk-tests-" + std::to_string(::getpid()));
    fs::create_directories(r);
    std::atexit([] {
      std::error_code ec;
      fs::remove_all(fs::temp_directory_path() / ("mtk-tests-" + std::to_string(::getpid())), ec);
    });
    return r;
  }();
  fs::path dir = root / std::to_string(counter++);
  fs::create_directories(dir);
  return dir;
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_file(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::vector<fs::path> files_with_extension(const fs::path& root, const std::vector<std::string>& extensions) {
  std::vector<fs::path> out;
  for (const auto& item : fs::recursive_directory_iterator(root)) {
    if (!item.is_regular_file()) continue;
    std::string ext = item.path().extension().string();
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (!ext.empty()) ext.erase(0, 1);
    if (std::find(extensions.begin(), extensions.end(), ext) != extensions.end()) out.push_back(item.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace mtk::test
