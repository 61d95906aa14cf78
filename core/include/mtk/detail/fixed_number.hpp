#pragma once
// Numbers with a fixed count of decimals for the text exporters: the same characters as
// std::to_chars(chars_format::fixed), several times faster. to_chars expands the binary value
// exactly; here one multiplication and integer digits do, unless the scaled value lies within
// a few ulps of a half (where that multiplication could round the other way), and then
// to_chars does. A negative value that prints as zero loses its sign ("-0.000" is noise).

#include <mtk/detail/huge_pages.hpp>
#include <mtk/detail/parallel.hpp>
#include <mtk/error.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <string_view>
#include <utility>
#include <vector>

namespace mtk::detail {

// std::to_chars's fixed text of v, without the sign of what prints as zero. `buffer` must
// hold 64 characters; the text returned lives in it.
inline std::string_view exact_fixed_number(double v, int decimals, char* buffer) {
  auto [p, ec] = std::to_chars(buffer, buffer + 64, v, std::chars_format::fixed, decimals);
  if (ec != std::errc()) throw Error(ErrorCode::internal, "number does not fit the output format");
  std::string_view text(buffer, static_cast<std::size_t>(p - buffer));
  if (text.front() == '-' && text.find_first_not_of("-0.") == std::string_view::npos) text.remove_prefix(1);
  return text;
}

// `buffer` must hold 64 characters; the text returned lives in it.
inline std::string_view fixed_number(double v, int decimals, char* buffer) {
  static constexpr double powers[] = {1, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9};
  const double scaled = std::abs(v) * (decimals >= 0 && decimals <= 9 ? powers[decimals] : 0.0);
  const double whole = std::floor(scaled), fraction = scaled - whole;
  if (decimals >= 0 && decimals <= 9 && std::abs(v) < 1e9 &&
      std::abs(fraction - 0.5) > 4 * std::numeric_limits<double>::epsilon() * (scaled + 1)) {
    auto digits = static_cast<std::uint64_t>(fraction > 0.5 ? whole + 1 : whole);
    const bool negative = std::signbit(v) && digits != 0;  // what prints as zero has no sign
    // Backwards from the end: decimals (two at a time), the point, the integer part, the sign.
    static constexpr char pairs[] =
        "0001020304050607080910111213141516171819202122232425262728293031323334353637383940414243444546474849"
        "5051525354555657585960616263646566676869707172737475767778798081828384858687888990919293949596979899";
    char* end = buffer + 40;
    char* p = end;
    int d = 0;
    for (; d + 2 <= decimals; d += 2, digits /= 100) {
      p -= 2;
      std::memcpy(p, pairs + 2 * (digits % 100), 2);
    }
    if (d < decimals) {
      *--p = static_cast<char>('0' + digits % 10);
      digits /= 10;
    }
    if (decimals > 0) *--p = '.';
    while (digits >= 10) {
      p -= 2;
      std::memcpy(p, pairs + 2 * (digits % 100), 2);
      digits /= 100;
    }
    if (digits > 0 || *p == '.' || p == end) *--p = static_cast<char>('0' + digits);
    if (negative) *--p = '-';
    return std::string_view(p, static_cast<std::size_t>(end - p));
  }
  return exact_fixed_number(v, decimals, buffer);
}

// exact_fixed_number written to `out`; out of line, so write_fixed's fast path inlines.
[[gnu::noinline, gnu::cold]] inline char* write_exact_fixed(char* out, double v, int decimals) {
  char buffer[64];
  const std::string_view text = exact_fixed_number(v, decimals, buffer);
  std::memcpy(out, text.data(), text.size());
  return out + text.size();
}

// fixed_number with the decimals known at compile time, written straight to `out` (which
// must have room for 64 characters); returns the end. Half as costly per number: the
// digit splits are divisions by constants and nothing is copied from a scratch buffer.
template <int Decimals>
[[gnu::always_inline]] inline char* write_fixed(char* out, double v) {
  static_assert(Decimals >= 0 && Decimals <= 9);
  constexpr std::uint64_t scale = [] {
    std::uint64_t p = 1;
    for (int i = 0; i < Decimals; ++i) p *= 10;
    return p;
  }();
  static constexpr char pairs[] =
      "0001020304050607080910111213141516171819202122232425262728293031323334353637383940414243444546474849"
      "5051525354555657585960616263646566676869707172737475767778798081828384858687888990919293949596979899";
  const double magnitude = std::abs(v);
  if (magnitude < 1e9) {
    const double scaled = magnitude * static_cast<double>(scale);
    const auto truncated = static_cast<std::int64_t>(scaled);  // floor: scaled >= 0
    const double fraction = scaled - static_cast<double>(truncated);
    // As fixed_number: within a few ulps of a half, the exact expansion decides.
    if (std::abs(fraction - 0.5) > 4 * std::numeric_limits<double>::epsilon() * (scaled + 1)) {
      const auto digits = static_cast<std::uint64_t>(truncated + (fraction > 0.5));
      *out = '-';
      out += std::signbit(v) && digits != 0;  // what prints as zero has no sign
      std::uint64_t whole = digits / scale;
      if (whole < 1000) {  // the usual case, without a branch on the digit count
        const auto w = static_cast<std::uint32_t>(whole);
        char three[5] = {};  // three digits, then room for the 3-byte copy of the last one
        three[0] = static_cast<char>('0' + w / 100);
        std::memcpy(three + 1, pairs + 2 * (w % 100), 2);
        const int count = 1 + (w >= 10) + (w >= 100);
        std::memcpy(out, three + 3 - count, 3);  // what lies past `count` is overwritten below
        out += count;
      } else {
        char tmp[24];
        char* p = tmp + sizeof tmp;
        for (; whole >= 100; whole /= 100) std::memcpy(p -= 2, pairs + 2 * (whole % 100), 2);
        if (whole >= 10)
          std::memcpy(p -= 2, pairs + 2 * whole, 2);
        else
          *--p = static_cast<char>('0' + whole);
        const auto count = static_cast<std::size_t>(tmp + sizeof tmp - p);
        std::memcpy(out, p, count);
        out += count;
      }
      if constexpr (Decimals > 0) {
        std::uint64_t fraction_digits = digits % scale;
        *out = '.';
        char* p = out + 1 + Decimals;
        int d = Decimals;
        for (; d >= 2; d -= 2, fraction_digits /= 100) std::memcpy(p -= 2, pairs + 2 * (fraction_digits % 100), 2);
        if (d == 1) *--p = static_cast<char>('0' + fraction_digits);
        out += 1 + Decimals;
      }
      return out;
    }
  }
  return write_exact_fixed(out, v, Decimals);
}

// Text built from many short pieces, for the exporters' rows: each number is formatted in
// place and copied as one fixed 32-byte move (no call, no per-append capacity check of
// std::string, which was 15% of a CSV export). The buffer is kept when cleared.
class NumberText {
 public:
  NumberText() = default;
  NumberText(NumberText&& other) noexcept { *this = std::move(other); }
  NumberText& operator=(NumberText&& other) noexcept {
    data_ = std::move(other.data_);
    size_ = std::exchange(other.size_, 0);
    capacity_ = std::exchange(other.capacity_, 0);
    return *this;
  }
  void clear() { size_ = 0; }
  // Room for `bytes` in all, so a part's text is not copied over and over as it grows.
  void reserve(std::size_t bytes) {
    if (bytes > capacity_) grow(bytes);
  }
  std::string_view view() const { return std::string_view(data_.get(), size_); }
  void put(char c) {
    room(1);
    data_[size_++] = c;
  }
  void put(std::string_view s) {
    room(s.size());
    std::memcpy(data_.get() + size_, s.data(), s.size());
    size_ += s.size();
  }
  void number(double v, int decimals) {
    room(slack);
    switch (decimals) {  // one predictable jump: the exporters use one count for a whole file
      case 0:
        return put_fixed<0>(v);
      case 1:
        return put_fixed<1>(v);
      case 2:
        return put_fixed<2>(v);
      case 3:
        return put_fixed<3>(v);
      case 4:
        return put_fixed<4>(v);
      case 5:
        return put_fixed<5>(v);
      case 6:
        return put_fixed<6>(v);
      case 7:
        return put_fixed<7>(v);
      case 8:
        return put_fixed<8>(v);
      case 9:
        return put_fixed<9>(v);
      default:
        break;
    }
    alignas(16) char tmp[2 * slack + 64];                                // exact_fixed_number's 64, plus what the fixed move reads past
    const std::string_view text = exact_fixed_number(v, decimals, tmp);  // more than 9 decimals
    if (text.size() <= slack) {
      std::memcpy(data_.get() + size_, text.data(), slack);
      size_ += text.size();
    } else {
      put(text);
    }
  }

 private:
  static constexpr std::size_t slack = 64;  // write_fixed's room
  template <int Decimals>
  void put_fixed(double v) {
    size_ = static_cast<std::size_t>(write_fixed<Decimals>(data_.get() + size_, v) - data_.get());
  }
  void room(std::size_t n) {
    if (size_ + n + slack <= capacity_) return;
    grow(std::max<std::size_t>(2 * capacity_, size_ + n + slack + 4096));
  }
  void grow(std::size_t capacity) {
    auto grown = std::make_unique_for_overwrite<char[]>(capacity);
    advise_huge_pages(grown.get(), capacity);
    if (size_) std::memcpy(grown.get(), data_.get(), size_);
    data_ = std::move(grown);
    capacity_ = capacity;
  }
  std::unique_ptr<char[]> data_;
  std::size_t size_ = 0, capacity_ = 0;
};

// The text exporters' rows in parallel: frames [begin, begin + count) split into `parts`
// consecutive ranges, part p formatted by format_range(text, from, to) into texts[p] on a
// thread of its own; the caller then writes texts[0..parts) in order. While a part works its
// text lives on its thread's stack: side by side in `texts` the objects share a cache line,
// and every append writes the size (two threads ran slower than one).
// `bytes_per_frame` (an estimate) sizes each part's text before it is written.
template <class FormatRange>
void format_in_parts(std::vector<NumberText>& texts, std::size_t parts, int begin, int count, std::size_t bytes_per_frame,
                     FormatRange&& format_range) {
  run_parts(parts, [&](std::size_t part) {
    NumberText text = std::move(texts[part]);
    text.clear();
    text.reserve(bytes_per_frame * (static_cast<std::size_t>(count) / parts + 1));
    const PartRange range = part_range(static_cast<std::size_t>(count), part, parts);
    format_range(text, begin + range.begin, begin + range.end);
    texts[part] = std::move(text);
  });
}

}  // namespace mtk::detail
