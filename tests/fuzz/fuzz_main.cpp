// libFuzzer entry for one target, chosen at build time (MTK_FUZZ_TARGET).
#include "targets.hpp"

#include <cstdlib>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const mtk::fuzz::Target* target = mtk::fuzz::find_target(MTK_FUZZ_TARGET);
  if (!target) std::abort();
  target->run(data, size);
  return 0;
}
