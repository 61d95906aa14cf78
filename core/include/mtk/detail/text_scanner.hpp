#pragma once
// A cursor over the bytes of a text file that knows its line and column, for the
// hand-written parsers of the formats. Bytes are bytes: non-UTF-8 text (Latin-1 comments)
// passes through untouched; CR before LF and tabs are plain blanks.
// Every failure throws Error(bad_input) located at "file:line:column".

#include <mtk/error.hpp>

#include <cctype>
#include <charconv>
#include <cmath>
#include <string>
#include <string_view>

namespace mtk {

class TextScanner {
 public:
  // `text` starts at the beginning of line `first_line` of `file` (a part of a larger text
  // can be scanned on its own thread with correct locations).
  TextScanner(std::string_view text, std::string file, int first_line = 1)
      : begin_(text.data()),
        p_(text.data()),
        end_(text.data() + text.size()),
        line_start_(text.data()),
        line_(first_line),
        file_(std::move(file)) {
    // A UTF-8 byte-order mark, which some Windows editors write, is no content.
    if (first_line == 1 && text.substr(0, 3) == "\xEF\xBB\xBF") p_ = line_start_ = begin_ + 3;
  }

  static bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }
  static bool is_space(char c) { return is_blank(c) || c == '\n'; }

  bool at_end() const { return p_ >= end_; }
  char peek() const { return p_ < end_ ? *p_ : '\0'; }
  int line() const { return line_; }
  std::size_t offset() const { return static_cast<std::size_t>(p_ - begin_); }
  const std::string& file() const { return file_; }
  const char* position() const { return p_; }

  SourceLocation location() const { return location_at(p_); }
  // `where` must lie on the current line.
  SourceLocation location_at(const char* where) const { return SourceLocation{file_, line_, static_cast<int>(where - line_start_) + 1}; }

  [[noreturn]] void fail(const std::string& message) const { throw Error(ErrorCode::bad_input, message, location()); }
  [[noreturn]] void fail_at(const char* where, const std::string& message) const {
    throw Error(ErrorCode::bad_input, message, location_at(where));
  }

  // Skips blanks on the current line.
  void skip_blank() {
    while (p_ < end_ && is_blank(*p_)) ++p_;
  }
  // Skips blanks and line breaks.
  void skip_space() {
    while (p_ < end_ && is_space(*p_)) {
      if (*p_ == '\n') new_line(p_ + 1);
      ++p_;
    }
  }
  // After skip_blank: true at a line break or the end of the text.
  bool at_line_end() {
    skip_blank();
    return p_ >= end_ || *p_ == '\n';
  }
  // Moves past the next line break (or to the end).
  void next_line() {
    while (p_ < end_ && *p_ != '\n') ++p_;
    if (p_ < end_) {
      ++p_;
      new_line(p_);
    }
  }
  // The rest of the current line without its line break or trailing blanks.
  std::string_view rest_of_line() {
    skip_blank();
    const char* start = p_;
    while (p_ < end_ && *p_ != '\n') ++p_;
    const char* stop = p_;
    while (stop > start && is_blank(stop[-1])) --stop;
    return {start, static_cast<std::size_t>(stop - start)};
  }
  // Fails unless only blanks remain on this line; then moves to the next line.
  void expect_line_end(const char* after) {
    if (!at_line_end()) fail(std::string("unexpected '") + std::string(peek_word()) + "' after " + after);
    next_line();
  }

  // Next run of non-space bytes, crossing line breaks; empty at the end of the text.
  std::string_view word() {
    skip_space();
    return take_word();
  }
  // Next run of non-space bytes on the current line; empty at the line end.
  std::string_view word_in_line() {
    skip_blank();
    return take_word();
  }
  // From here to the end of the line, without moving.
  std::string_view line_ahead() const {
    const char* q = p_;
    while (q < end_ && *q != '\n') ++q;
    return {p_, static_cast<std::size_t>(q - p_)};
  }
  std::string_view peek_word() const {
    const char* q = p_;
    while (q < end_ && !is_space(*q)) ++q;
    return {p_, static_cast<std::size_t>(q - p_)};
  }
  // Fails unless the next word (crossing lines) is `expected`.
  void expect_word(std::string_view expected) {
    skip_space();
    if (at_end()) fail("expected " + std::string(expected) + ", found end of file");
    const char* start = p_;
    std::string_view w = take_word();
    if (w != expected) fail_at(start, "expected " + std::string(expected) + ", found '" + std::string(w) + "'");
  }

  // A finite number on the current line. `what` names it in messages ("OFFSET value").
  double number_in_line(const char* what) {
    skip_blank();
    return parse_number(what);
  }
  // The next number of a row: false at the end of the line (or text), else the value.
  // One call per value, for the hot loops of motion data.
  bool next_number_in_row(double& value, const char* what) {
    while (p_ < end_ && is_blank(*p_)) ++p_;
    if (p_ >= end_ || *p_ == '\n') return false;
    if (const char* q = parse_plain_decimal(p_, value)) {
      p_ = q;
      return true;
    }
    value = parse_number(what);
    return true;
  }
  // A finite number, crossing line breaks.
  double number(const char* what) {
    skip_space();
    return parse_number(what);
  }
  // An integer on the current line.
  long long integer_in_line(const char* what) {
    skip_blank();
    const char* start = p_;
    if (p_ >= end_ || *p_ == '\n') fail(std::string("expected ") + what + ", found end of line");
    long long value = 0;
    auto [q, ec] = std::from_chars(p_, end_, value);
    if (ec == std::errc::result_out_of_range) fail_at(start, std::string(what) + " is out of range: '" + std::string(peek_word()) + "'");
    if (ec != std::errc() || (q < end_ && !is_space(*q)))
      fail_at(start, std::string("expected ") + what + " (an integer), found '" + std::string(peek_word()) + "'");
    p_ = q;
    return value;
  }

 private:
  void new_line(const char* next) {
    ++line_;
    line_start_ = next;
  }
  std::string_view take_word() {
    const char* start = p_;
    while (p_ < end_ && !is_space(*p_)) ++p_;
    return {start, static_cast<std::size_t>(p_ - start)};
  }
  double parse_number(const char* what) {
    const char* start = p_;
    if (p_ >= end_ || *p_ == '\n') fail(std::string("expected ") + what + ", found end of " + (p_ >= end_ ? "file" : "line"));
    const char* first = p_;
    // std::from_chars takes no leading '+'; files written by some tools have one.
    if (*first == '+' && first + 1 < end_ && (std::isdigit(static_cast<unsigned char>(first[1])) || first[1] == '.')) ++first;
    double value = 0;
    if (const char* q = parse_plain_decimal(first, value)) {
      p_ = q;
      return value;
    }
    auto [q, ec] = std::from_chars(first, end_, value, std::chars_format::general);
    if (ec != std::errc() || (q < end_ && !is_space(*q))) {
      if (ec == std::errc::result_out_of_range) fail_at(start, std::string(what) + " is out of range: '" + std::string(peek_word()) + "'");
      fail_at(start, std::string("expected ") + what + " (a number), found '" + std::string(peek_word()) + "'");
    }
    if (!std::isfinite(value)) fail_at(start, std::string(what) + " is not a finite number: '" + std::string(peek_word()) + "'");
    p_ = q;
    return value;
  }

  // Fast path for the numbers mocap files are made of: [-]digits[.digits][e[+-]digits]
  // followed by a space or the end. With at most 15 significant digits and a decimal
  // exponent within +-22, both the digits and the power of ten are exact doubles, so one
  // correctly rounded multiplication or division gives the same double as std::from_chars
  // (Clinger's fast path). Anything else returns nullptr and takes the general path.
  const char* parse_plain_decimal(const char* p, double& out) const {
    static constexpr double powers[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                        1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
    bool negative = false;
    if (p < end_ && *p == '-') {
      negative = true;
      ++p;
    }
    unsigned long long digits = 0;
    int significant = 0;
    int decimals = 0;
    const char* start = p;
    while (p < end_ && static_cast<unsigned>(*p - '0') < 10) {
      digits = digits * 10 + static_cast<unsigned>(*p - '0');
      significant += (digits != 0);
      ++p;
    }
    bool any = p != start;
    if (p < end_ && *p == '.') {
      ++p;
      const char* frac = p;
      while (p < end_ && static_cast<unsigned>(*p - '0') < 10) {
        digits = digits * 10 + static_cast<unsigned>(*p - '0');
        significant += (digits != 0);
        ++p;
      }
      decimals = static_cast<int>(p - frac);
      any = any || decimals > 0;
    }
    if (!any || significant > 15) return nullptr;
    int exponent = -decimals;
    if (p < end_ && (*p == 'e' || *p == 'E')) {
      ++p;
      bool negative_exponent = false;
      if (p < end_ && (*p == '-' || *p == '+')) negative_exponent = *p++ == '-';
      const char* exponent_start = p;
      int e = 0;
      while (p < end_ && static_cast<unsigned>(*p - '0') < 10 && e < 1000) e = e * 10 + (*p++ - '0');
      if (p == exponent_start) return nullptr;
      exponent += negative_exponent ? -e : e;
    }
    if (exponent < -22 || exponent > 22 || (p < end_ && !is_space(*p))) return nullptr;
    double v = static_cast<double>(digits);
    if (exponent < 0)
      v /= powers[-exponent];
    else if (exponent > 0)
      v *= powers[exponent];
    out = negative ? -v : v;
    return p;
  }

  const char* begin_;
  const char* p_;
  const char* end_;
  const char* line_start_;
  int line_;
  std::string file_;
};

}  // namespace mtk
