#pragma once
// Work that a third-party parser does on a stranger's file, run where its crash cannot take
// mtk down: a child process (fork) with an address-space and CPU-time limit. Whatever the
// parser does there (overflow its stack on deep nesting, abort on an assertion, allocate
// for a decompression bomb) ends as an mtk::Error naming the file, and the caller goes on.

#include <cstddef>
#include <functional>
#include <string>

namespace mtk {

struct IsolationLimits {
  std::size_t memory_bytes = 0;  // address space the work may add to what the process has; 0: no limit
  double cpu_seconds = 0;        // CPU time the work may take; 0: no limit
  std::string memory_hint;       // how the user raises the memory budget ("--opt max_memory=MB")
};

// Runs `work` in a child process and returns the bytes it returned. An mtk::Error it throws
// comes back as that Error; a crash, the memory limit or the CPU limit comes back as
// Error(bad_input) naming `file` and what was running (`who`, "Assimp"). Under
// AddressSanitizer the memory limit is not applied (its shadow memory needs the address
// space); MTK_IN_PROCESS=1 runs the work in this process (a debugger, a fuzzer).
std::string run_isolated(const std::function<std::string()>& work, const IsolationLimits& limits, const std::string& file,
                         const std::string& who);

}  // namespace mtk
