#include "timings.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace mtk::cli {

void Timings::lap(std::string phase, std::string detail) {
  const Clock::time_point now = Clock::now();
  const double seconds = std::chrono::duration<double>(now - last_).count();
  last_ = now;
  for (Phase& p : phases_) {
    if (p.name != phase) continue;
    p.seconds += seconds;
    p.detail = std::to_string(++p.times) + " times";
    return;
  }
  phases_.push_back({std::move(phase), std::move(detail), seconds});
}

double Timings::resident_bytes() {
  long pages = 0, resident = 0;
  if (std::FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
    std::fclose(f);
  }
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE));
}

double Timings::since_lap() const { return std::chrono::duration<double>(Clock::now() - last_).count(); }

std::string Timings::amount(std::uintmax_t bytes, double seconds, long long frames) {
  char text[160];
  const double mb = static_cast<double>(bytes) / 1e6;
  int n = std::snprintf(text, sizeof text, "%.1f MB", mb);
  if (seconds > 0) n += std::snprintf(text + n, sizeof text - static_cast<std::size_t>(n), ", %.0f MB/s", mb / seconds);
  if (frames >= 0) std::snprintf(text + n, sizeof text - static_cast<std::size_t>(n), ", %lld frames", frames);
  return text;
}

void Timings::print(std::ostream& out) const {
  const double total = std::chrono::duration<double>(Clock::now() - start_).count();
  std::size_t width = 5;
  for (const Phase& p : phases_) width = std::max(width, p.name.size());
  char line[512];
  out << "mtk: timings (wall clock, from the start of main)\n";
  for (const Phase& p : phases_) {
    std::snprintf(line, sizeof line, "  %-*s %9.1f ms %5.1f %%%s%s\n", static_cast<int>(width), p.name.c_str(), p.seconds * 1e3,
                  total > 0 ? 100 * p.seconds / total : 0.0, p.detail.empty() ? "" : "   ", p.detail.c_str());
    out << line;
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const double user = static_cast<double>(usage.ru_utime.tv_sec) + static_cast<double>(usage.ru_utime.tv_usec) * 1e-6;
  const double system = static_cast<double>(usage.ru_stime.tv_sec) + static_cast<double>(usage.ru_stime.tv_usec) * 1e-6;
  const double peak = static_cast<double>(usage.ru_maxrss) * 1024.0 / 1e6;  // ru_maxrss is in KiB
  // Peak memory less what the program held at the start: what the work itself took.
  const double grown = std::max(0.0, peak * 1e6 - resident_at_start_);
  int n = std::snprintf(line, sizeof line,
                        "  %-*s %9.1f ms          CPU %.0f ms user + %.0f ms system; peak memory %.1f MB, %.1f MB over the start",
                        static_cast<int>(width), "total", total * 1e3, user * 1e3, system * 1e3, peak, grown / 1e6);
  if (input_bytes > 0)
    std::snprintf(line + n, sizeof line - static_cast<std::size_t>(n), " (%.2fx the input)", grown / static_cast<double>(input_bytes));
  out << line << "\n";
}

}  // namespace mtk::cli
