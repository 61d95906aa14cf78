// libFuzzer entry for one target, chosen at build time (MTK_FUZZ_TARGET).
#include "targets.hpp"

#include <cstdlib>

// Third-party parsers run in this process, not in a child (detail/isolated.hpp): the fuzzer
// sees their coverage and their crashes, which the product would turn into messages.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  setenv("MTK_IN_PROCESS", "1", 1);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const mtk::fuzz::Target* target = mtk::fuzz::find_target(MTK_FUZZ_TARGET);
  if (!target) std::abort();
  target->run(data, size);
  return 0;
}
