#include <mtk/detail/fixed_number.hpp>

#include "cpu_features.hpp"

#include <cstdint>
#include <cstring>
#include <limits>

namespace mtk::detail {

namespace {

char* write_fixed_row_one_by_one(char* out, const double* values, std::size_t n, int decimals, char separator) {
  for (std::size_t i = 0; i < n; ++i) {
    if (i) *out++ = separator;
    out = write_fixed(out, values[i], decimals);
  }
  return out;
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define MTK_FIXED_ROW_AVX512 1

// Eight lanes of AVX-512 through the compiler's vector types (GCC and Clang both have them).
// One by one, write_fixed spends some 70 instructions a number on the scaling, the rounding
// test and the digit splits; here those run for 8 numbers at once and only the stores are
// left per number (2.6x as fast on degrees with 6 decimals). SSE2's lack of double-to-int64
// conversion makes the same code slower than write_fixed, so it runs only where AVX-512 does.
// C-style casts between these types reinterpret the bits (as the vector extensions define).
using Doubles = double __attribute__((vector_size(64)));
using Signed = std::int64_t __attribute__((vector_size(64)));
using Unsigned = std::uint64_t __attribute__((vector_size(64)));
constexpr std::size_t lanes = 8;

// Decimals 1-8 (one 64-bit word holds the fraction's digits), values under 1000 (three
// integer digits): the rest, and anything within a few ulps of a half, goes to write_fixed,
// which decides exactly as for one number, so the bytes are the same.
[[gnu::target("avx512f,avx512dq,avx512vl,avx512bw")]] char* write_fixed_row_avx512(char* out, const double* values, std::size_t n,
                                                                                   int decimals, char separator) {
  double scale = 1;
  for (int d = 0; d < decimals; ++d) scale *= 10;
  const auto scale_int = static_cast<std::uint64_t>(scale);
  const auto fraction_shift = static_cast<std::uint64_t>(8 * (8 - decimals));
  constexpr std::uint64_t magnitude_bits = 0x7fffffffffffffffULL;
  for (std::size_t begin = 0; begin < n; begin += lanes) {
    const std::size_t count = std::min(lanes, n - begin);
    Doubles v = {};
    std::memcpy(&v, values + begin, count * sizeof(double));
    const auto bits = (Unsigned)(v);
    const Unsigned magnitude_of = bits & magnitude_bits;
    const auto magnitude = (Doubles)(magnitude_of);
    const Signed in_range = magnitude < 1000.5;  // -1 or 0 per lane; false for NaN
    // Out-of-range lanes scale 0, so no conversion below overflows.
    const Unsigned scaled_bits = (Unsigned)(magnitude * scale) & (Unsigned)(in_range);
    const auto scaled = (Doubles)(scaled_bits);
    const Signed truncated = __builtin_convertvector(scaled, Signed);  // floor: scaled >= 0
    const Doubles fraction = scaled - __builtin_convertvector(truncated, Doubles);
    const Unsigned off_half_bits = (Unsigned)(fraction - 0.5) & magnitude_bits;
    const Signed clear_of_half = (Doubles)(off_half_bits) > 4 * std::numeric_limits<double>::epsilon() * (scaled + 1);
    const auto digits = (Unsigned)(truncated - (fraction > 0.5));  // the mask is -1
    // digits / scale: exact in doubles (digits < 2^53, and the quotient's fraction is at most
    // 1 - 10^-8, far from rounding up to the next integer at these magnitudes).
    const Signed whole_signed = __builtin_convertvector(__builtin_convertvector(digits, Doubles) / scale, Signed);
    const auto whole = (Unsigned)(whole_signed);
    const Signed fast = in_range & clear_of_half & (Signed)(whole < 1000);
    const Unsigned negative = (bits >> 63) & (Unsigned)(digits != 0);  // what prints as zero has no sign
    // Integer digits: hundreds, tens, ones (the multiply-shifts are exact below 1000), the
    // leading zeros shifted out so one 4-byte store writes them.
    const Unsigned hundreds = (whole * 41) >> 12, below_hundred = whole - hundreds * 100;
    const Unsigned tens = (below_hundred * 103) >> 10, ones = below_hundred - tens * 10;
    const Unsigned length = 1 - (Unsigned)(whole >= 10) - (Unsigned)(whole >= 100);
    const Unsigned whole_text = ((hundreds + '0') | ((tens + '0') << 8) | ((ones + '0') << 16)) >> ((3 - length) * 8);
    // Fraction digits (< 10^8) as eight characters in one word, first digit in the lowest
    // byte: split into two 4-digit halves, each into two 2-digit halves, each into digits,
    // all in parallel within the word; then the leading zeros beyond `decimals` shifted out.
    const Unsigned fraction_digits = digits - whole * scale_int;
    const Unsigned upper = (fraction_digits * 109951163ULL) >> 40;  // / 10^4, exact below 10^8
    const Unsigned quarters = upper | ((fraction_digits - upper * 10000) << 32);
    const Unsigned upper_pairs = ((quarters * 10486) >> 20) & ((0x7FULL << 32) | 0x7F);  // / 100 per half
    const Unsigned pairs = ((quarters - 100 * upper_pairs) << 16) + upper_pairs;
    Unsigned digit_bytes = ((pairs * 103) >> 10) & ((0xFULL << 48) | (0xFULL << 32) | (0xFULL << 16) | 0xF);  // / 10 per pair
    digit_bytes += (pairs - 10 * digit_bytes) << 8;
    const Unsigned fraction_text = (digit_bytes + 0x3030303030303030ULL) >> fraction_shift;
    for (std::size_t i = 0; i < count; ++i) {
      if (begin + i) *out++ = separator;
      if (fast[i]) [[likely]] {
        *out = '-';
        out += negative[i];
        const auto integer_text = static_cast<std::uint32_t>(whole_text[i]);
        std::memcpy(out, &integer_text, 4);  // the bytes past `length` are overwritten next
        out += length[i];
        *out = '.';
        const std::uint64_t decimals_text = fraction_text[i];
        std::memcpy(out + 1, &decimals_text, 8);  // likewise past `decimals`
        out += 1 + decimals;
      } else {
        out = write_fixed(out, v[i], decimals);
      }
    }
  }
  return out;
}

#endif

}  // namespace

char* write_fixed_row(char* out, const double* values, std::size_t n, int decimals, char separator) {
#if MTK_FIXED_ROW_AVX512
  if (decimals >= 1 && decimals <= 8 && cpu::has_avx512()) return write_fixed_row_avx512(out, values, n, decimals, separator);
#endif
  return write_fixed_row_one_by_one(out, values, n, decimals, separator);
}

}  // namespace mtk::detail
