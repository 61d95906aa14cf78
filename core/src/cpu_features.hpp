#pragma once
// What the CPU mtk runs on can do, for the few loops that pick AVX-512 code at run time (the
// package is built for any x86-64). Private to core/src.

namespace mtk::cpu {

// AVX-512 F, DQ, VL and BW: what the Skylake-SP, Ice Lake, Sapphire Rapids and Zen 4
// servers have, and all the AVX-512 code in core needs.
inline bool has_avx512() {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  static const bool has = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl") &&
           __builtin_cpu_supports("avx512bw");
  }();
  return has;
#else
  return false;
#endif
}

}  // namespace mtk::cpu
