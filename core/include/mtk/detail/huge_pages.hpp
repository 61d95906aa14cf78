#pragma once
// Large buffers in 2 MB pages where the kernel allows it (transparent huge pages in
// "madvise" mode, Debian's default): their first touch then takes one page fault per 2 MB
// instead of one per 4 KB. On this virtual machine faulting in a 41 MB BVH's motion arrays
// page by page was a fifth of `mtk info` on it (perf). Only whole 2 MB spans inside the
// block are advised; smaller blocks are left alone.

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>

namespace mtk::detail {

inline void advise_huge_pages(const void* data, std::size_t bytes) {
  constexpr std::uintptr_t huge = std::uintptr_t{2} << 20;
  const auto begin = reinterpret_cast<std::uintptr_t>(data);
  const std::uintptr_t first = (begin + huge - 1) & ~(huge - 1), last = (begin + bytes) & ~(huge - 1);
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
}

}  // namespace mtk::detail
