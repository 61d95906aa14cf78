#pragma once
// Runs independent parts of one job on threads (part 0 on the calling thread) and rethrows
// the exception of the earliest failing part, so errors read as if parsed in order.

#include <exception>
#include <thread>
#include <vector>

namespace mtk {

template <class Part>
void run_parts(std::size_t parts, Part&& part) {
  std::vector<std::exception_ptr> errors(parts);
  auto guarded = [&](std::size_t i) {
    try {
      part(i);
    } catch (...) {
      errors[i] = std::current_exception();
    }
  };
  std::vector<std::thread> threads;
  threads.reserve(parts > 0 ? parts - 1 : 0);
  for (std::size_t i = 1; i < parts; ++i) threads.emplace_back(guarded, i);
  if (parts > 0) guarded(0);
  for (auto& t : threads) t.join();
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace mtk
