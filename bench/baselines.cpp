#include "baselines.hpp"

#include <assimp/cimport.h>
#include <assimp/scene.h>

#include <dlfcn.h>

#include <charconv>
#include <chrono>
#include <cstring>
#include <fstream>

namespace mtk::bench {

namespace {
double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

long status_field(const char* key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::size_t n = std::strlen(key);
  while (std::getline(in, line))
    if (line.compare(0, n, key) == 0) return std::stol(line.substr(n)) * 1024;  // kB
  return -1;
}
}  // namespace

namespace {

// Assimp's C entry points, looked up when a benchmark first asks for them: mtk links no
// Assimp of its own for the baseline (the assimp plugin's library is already loaded, so
// this finds it).
struct AssimpEntryPoints {
  decltype(&aiImportFile) import_file = nullptr;
  decltype(&aiReleaseImport) release_import = nullptr;
  decltype(&aiGetErrorString) error_string = nullptr;
  decltype(&aiIsExtensionSupported) extension_supported = nullptr;
  std::string missing;
};

const AssimpEntryPoints& assimp() {
  static const AssimpEntryPoints entry = [] {
    AssimpEntryPoints e;
    void* library = dlopen(MTK_ASSIMP_LIBRARY, RTLD_NOW | RTLD_LOCAL);
    if (!library) {
      e.missing = std::string("cannot load ") + MTK_ASSIMP_LIBRARY + ": " + dlerror();
      return e;
    }
    e.import_file = reinterpret_cast<decltype(&aiImportFile)>(dlsym(library, "aiImportFile"));
    e.release_import = reinterpret_cast<decltype(&aiReleaseImport)>(dlsym(library, "aiReleaseImport"));
    e.error_string = reinterpret_cast<decltype(&aiGetErrorString)>(dlsym(library, "aiGetErrorString"));
    e.extension_supported = reinterpret_cast<decltype(&aiIsExtensionSupported)>(dlsym(library, "aiIsExtensionSupported"));
    if (!e.import_file || !e.release_import || !e.error_string || !e.extension_supported)
      e.missing = std::string(MTK_ASSIMP_LIBRARY) + " lacks Assimp's C entry points";
    return e;
  }();
  return entry;
}

}  // namespace

double assimp_read_seconds(const std::string& path, std::string& error) {
  const AssimpEntryPoints& a = assimp();
  if (!a.missing.empty()) {
    error = a.missing;
    return -1;
  }
  double start = now();
  const aiScene* scene = a.import_file(path.c_str(), 0);
  double seconds = now() - start;
  if (!scene) {
    error = a.error_string();
    return -1;
  }
  a.release_import(scene);
  return seconds;
}

bool assimp_reads_extension(const std::string& path) {
  const AssimpEntryPoints& a = assimp();
  auto dot = path.rfind('.');
  return a.missing.empty() && dot != std::string::npos && a.extension_supported(path.substr(dot).c_str()) == AI_TRUE;
}

double from_chars_scan_seconds(std::string_view bytes, std::size_t& numbers) {
  double start = now();
  const char* p = bytes.data();
  const char* end = p + bytes.size();
  double sum = 0;
  numbers = 0;
  while (p < end) {
    double v;
    auto [q, ec] = std::from_chars(p, end, v);
    if (ec == std::errc()) {
      sum += v;
      ++numbers;
      p = q;
    } else {
      ++p;
    }
  }
  double seconds = now() - start;
  // Keep the sum observable so the loop is not optimised away.
  if (sum == 0.123456789) numbers += 1;
  return seconds;
}

long current_rss_bytes() { return status_field("VmRSS:"); }
long peak_rss_bytes() { return status_field("VmHWM:"); }

void reset_peak_rss() {
  std::ofstream out("/proc/self/clear_refs");
  out << "5";
}

}  // namespace mtk::bench
