#pragma once
// Numbers with a fixed count of decimals for the text exporters: the same characters as
// std::to_chars(chars_format::fixed), several times faster. to_chars expands the binary value
// exactly; here one multiplication and integer digits do, unless the scaled value lies within
// a few ulps of a half (where that multiplication could round the other way), and then
// to_chars does. A negative value that prints as zero loses its sign ("-0.000" is noise).

#include <mtk/error.hpp>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string_view>

namespace mtk::detail {

// `buffer` must hold 64 characters; the text returned lives in it.
inline std::string_view fixed_number(double v, int decimals, char* buffer) {
  static constexpr double powers[] = {1, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9};
  std::string_view text;
  const double scaled = std::abs(v) * (decimals >= 0 && decimals <= 9 ? powers[decimals] : 0.0);
  const double whole = std::floor(scaled), fraction = scaled - whole;
  if (decimals >= 0 && decimals <= 9 && std::abs(v) < 1e9 &&
      std::abs(fraction - 0.5) > 4 * std::numeric_limits<double>::epsilon() * (scaled + 1)) {
    auto digits = static_cast<std::uint64_t>(fraction > 0.5 ? whole + 1 : whole);
    // Backwards from the end: decimals, the point, the integer part, the sign.
    char* end = buffer + 40;
    char* p = end;
    for (int d = 0; d < decimals; ++d, digits /= 10) *--p = static_cast<char>('0' + digits % 10);
    if (decimals > 0) *--p = '.';
    do {
      *--p = static_cast<char>('0' + digits % 10);
      digits /= 10;
    } while (digits);
    if (std::signbit(v)) *--p = '-';
    text = std::string_view(p, static_cast<std::size_t>(end - p));
  } else {
    auto [p, ec] = std::to_chars(buffer, buffer + 64, v, std::chars_format::fixed, decimals);
    if (ec != std::errc()) throw Error(ErrorCode::internal, "number does not fit the output format");
    text = std::string_view(buffer, static_cast<std::size_t>(p - buffer));
  }
  if (text.front() == '-' && text.find_first_not_of("-0.") == std::string_view::npos) text.remove_prefix(1);
  return text;
}

}  // namespace mtk::detail
