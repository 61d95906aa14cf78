#pragma once
// Runs independent parts of one job on threads (part 0 on the calling thread) and rethrows
// the exception of the earliest failing part, so errors read as if parsed in order.

#include <cstddef>
#include <exception>
#include <thread>
#include <vector>

namespace mtk {

// Part `part` of [0, count) cut into `parts` consecutive ranges of near-equal size.
struct PartRange {
  int begin, end;
};
inline PartRange part_range(std::size_t count, std::size_t part, std::size_t parts) {
  return {static_cast<int>(count * part / parts), static_cast<int>(count * (part + 1) / parts)};
}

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
