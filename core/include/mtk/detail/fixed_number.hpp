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

// std::to_chars's fixed text of v, without the sign of what prints as zero, at `out` (room
// for 64 characters); returns the end. Out of line, so write_fixed's fast path inlines.
[[gnu::noinline, gnu::cold]] inline char* write_exact_fixed(char* out, double v, int decimals) {
  auto [end, ec] = std::to_chars(out, out + 64, v, std::chars_format::fixed, decimals);
  if (ec != std::errc()) throw Error(ErrorCode::internal, "number does not fit the output format");
  if (*out == '-' && std::string_view(out, static_cast<std::size_t>(end - out)).find_first_not_of("-0.") == std::string_view::npos) {
    std::memmove(out, out + 1, static_cast<std::size_t>(end - out - 1));
    --end;
  }
  return end;
}

// A number with `Decimals` decimals, written straight to `out` (which must have room for 64
// characters); returns the end. The count is a template argument so the digit splits are
// divisions by constants.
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

// write_fixed for a count of decimals known at run time: one predictable jump, since a
// file uses one count throughout; more than 9 decimals go to to_chars.
inline char* write_fixed(char* out, double v, int decimals) {
  switch (decimals) {
    case 0:
      return write_fixed<0>(out, v);
    case 1:
      return write_fixed<1>(out, v);
    case 2:
      return write_fixed<2>(out, v);
    case 3:
      return write_fixed<3>(out, v);
    case 4:
      return write_fixed<4>(out, v);
    case 5:
      return write_fixed<5>(out, v);
    case 6:
      return write_fixed<6>(out, v);
    case 7:
      return write_fixed<7>(out, v);
    case 8:
      return write_fixed<8>(out, v);
    case 9:
      return write_fixed<9>(out, v);
    default:
      return write_exact_fixed(out, v, decimals);
  }
}

// values[0..n) with `decimals` decimals, `separator` between them, at `out` (room for 64
// characters a value); returns the end. The same bytes as write_fixed one by one, several
// numbers at once where the CPU has the vector units for it (core/src/fixed_number.cpp).
char* write_fixed_row(char* out, const double* values, std::size_t n, int decimals, char separator);

// `buffer` must hold 64 characters; the text returned lives in it.
inline std::string_view fixed_number(double v, int decimals, char* buffer) {
  return std::string_view(buffer, static_cast<std::size_t>(write_fixed(buffer, v, decimals) - buffer));
}

// Text built from many short pieces, for the exporters' rows: each number is written in
// place after one capacity check (std::string's per-append checks and copies were 15% of a
// CSV export). The buffer is kept when cleared.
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
    size_ = static_cast<std::size_t>(write_fixed(data_.get() + size_, v, decimals) - data_.get());
  }

  // values[0..n) separated by `separator` (write_fixed_row).
  void numbers(const double* values, std::size_t n, int decimals, char separator) {
    room(n * (slack + 1));
    size_ = static_cast<std::size_t>(write_fixed_row(data_.get() + size_, values, n, decimals, separator) - data_.get());
  }

 private:
  static constexpr std::size_t slack = 64;  // write_fixed's room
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
    // Ten frames more than the estimate: a row's write checks for 65 bytes a value.
    text.reserve(bytes_per_frame * (static_cast<std::size_t>(count) / parts + 11));
    const PartRange range = part_range(static_cast<std::size_t>(count), part, parts);
    format_range(text, begin + range.begin, begin + range.end);
    texts[part] = std::move(text);
  });
}

}  // namespace mtk::detail
