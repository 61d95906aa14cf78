#include <mtk/error.hpp>

#include <cstdint>

namespace mtk {

const char* to_string(ErrorCode code) {
  switch (code) {
    case ErrorCode::usage:
      return "usage";
    case ErrorCode::bad_input:
      return "bad input";
    case ErrorCode::io:
      return "i/o";
    case ErrorCode::unsupported:
      return "unsupported";
    case ErrorCode::plugin:
      return "plugin";
    case ErrorCode::internal:
      return "internal";
  }
  return "unknown";
}

int exit_status(ErrorCode code) { return code == ErrorCode::usage ? 1 : 2; }

std::string SourceLocation::to_string() const {
  std::string out = file;
  if (line > 0) {
    out += ':' + std::to_string(line);
    if (column > 0) out += ':' + std::to_string(column);
  }
  return out;
}

Error::Error(ErrorCode code, std::string message, SourceLocation where, std::string plugin)
    : std::runtime_error(format(message, where, plugin)),
      code_(code),
      message_(std::move(message)),
      where_(std::move(where)),
      plugin_(std::move(plugin)) {}

std::string printable(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  static const char hex[] = "0123456789abcdef";
  for (char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u != 0x7f) {
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c == '\r') {
      out += "\\r";
    } else {
      out += "\\x";
      out += hex[u >> 4];
      out += hex[u & 15];
    }
  }
  return out;
}

std::string valid_utf8(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    std::size_t length = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xe ? 3 : (c >> 3) == 0x1e ? 4 : 0;
    bool ok = length > 0 && i + length <= text.size();
    for (std::size_t k = 1; ok && k < length; ++k) ok = (static_cast<unsigned char>(text[i + k]) & 0xc0) == 0x80;
    if (ok && length > 1) {
      // Overlong forms, surrogates and values past U+10FFFF are not UTF-8 either.
      std::uint32_t v = c & (0xff >> (length + 1));
      for (std::size_t k = 1; k < length; ++k) v = (v << 6) | (static_cast<unsigned char>(text[i + k]) & 0x3f);
      static const std::uint32_t least[] = {0, 0, 0x80, 0x800, 0x10000};
      ok = v >= least[length] && v <= 0x10ffff && (v < 0xd800 || v > 0xdfff);
    }
    if (ok) {
      out.append(text.substr(i, length));
      i += length;
    } else {
      out += "\xef\xbf\xbd";
      ++i;
    }
  }
  return out;
}

std::string Error::format(const std::string& message, const SourceLocation& where, const std::string& plugin) {
  std::string out;
  std::string place = where.to_string();
  if (!place.empty()) out = place + ": ";
  out += message;
  if (!plugin.empty()) out += " [" + plugin + "]";
  return printable(out);
}

Error Error::with_plugin(const std::string& plugin) const {
  if (!plugin_.empty()) return *this;
  return Error(code_, message_, where_, plugin);
}

Error Error::with_file(const std::string& file) const {
  if (!where_.file.empty()) return *this;
  SourceLocation where = where_;
  where.file = file;
  return Error(code_, message_, where, plugin_);
}

void throw_usage(const std::string& message) { throw Error(ErrorCode::usage, message); }

void throw_bad_input(const std::string& message, SourceLocation where) { throw Error(ErrorCode::bad_input, message, std::move(where)); }

}  // namespace mtk
