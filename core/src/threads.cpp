#include <mtk/threads.hpp>

#include <sched.h>

#include <atomic>
#include <charconv>
#include <cstdlib>
#include <cstring>
#include <thread>

namespace mtk {

namespace {

std::atomic<unsigned> chosen{0};

unsigned available_cores() {
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof set, &set) == 0) {
    const int n = CPU_COUNT(&set);
    if (n > 0) return static_cast<unsigned>(n);
  }
  return std::max(1u, std::thread::hardware_concurrency());
}

unsigned from_environment() {
  const char* text = std::getenv("MTK_THREADS");
  if (!text) return 0;
  unsigned n = 0;
  const char* end = text + std::strlen(text);
  const auto [stop, ec] = std::from_chars(text, end, n);
  return ec == std::errc() && stop == end ? n : 0;  // a value that is no count is ignored
}

}  // namespace

unsigned thread_budget() {
  if (const unsigned n = chosen.load(std::memory_order_relaxed)) return n;
  if (const unsigned n = from_environment()) return n;
  return available_cores();
}

void set_thread_budget(unsigned threads) { chosen.store(threads, std::memory_order_relaxed); }

}  // namespace mtk
