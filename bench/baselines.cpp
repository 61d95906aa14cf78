#include "baselines.hpp"

#include <assimp/scene.h>
#include <assimp/Importer.hpp>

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

double assimp_read_seconds(const std::string& path, std::string& error) {
  Assimp::Importer importer;
  double start = now();
  const aiScene* scene = importer.ReadFile(path, 0);
  double seconds = now() - start;
  if (!scene) {
    error = importer.GetErrorString();
    return -1;
  }
  return seconds;
}

bool assimp_reads_extension(const std::string& path) {
  Assimp::Importer importer;
  auto dot = path.rfind('.');
  return dot != std::string::npos && importer.IsExtensionSupported(path.substr(dot));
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
