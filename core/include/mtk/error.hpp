#pragma once
// One error type for all of mtk: a code, an optional place in a source file and the
// plugin that raised it. what() reads like a compiler diagnostic:
//   walk.bvh:57:12: expected OFFSET [bvh]

#include <stdexcept>
#include <string>
#include <string_view>

namespace mtk {

enum class ErrorCode {
  usage,        // the caller asked for something impossible (unknown option, missing argument)
  bad_input,    // the input file is malformed or inconsistent
  io,           // a file could not be opened, read or written
  unsupported,  // well-formed but uses a feature mtk does not handle
  plugin,       // a plugin failed to load or misbehaved
  internal,     // a bug in mtk
};

const char* to_string(ErrorCode code);

// Process exit status for an error: 1 for usage errors, 2 for everything else.
int exit_status(ErrorCode code);

struct SourceLocation {
  std::string file;
  int line = 0;    // 1-based, 0 when unknown
  int column = 0;  // 1-based, 0 when unknown

  std::string to_string() const;  // "file:line:col", as much as is known
};

class Error : public std::runtime_error {
 public:
  Error(ErrorCode code, std::string message, SourceLocation where = {}, std::string plugin = {});

  ErrorCode code() const { return code_; }
  const std::string& message() const { return message_; }
  const SourceLocation& where() const { return where_; }
  const std::string& plugin() const { return plugin_; }

  // Copies with a field filled in, keeping what is already known.
  Error with_plugin(const std::string& plugin) const;
  Error with_file(const std::string& file) const;

 private:
  static std::string format(const std::string& message, const SourceLocation& where, const std::string& plugin);

  ErrorCode code_;
  std::string message_;
  SourceLocation where_;
  std::string plugin_;
};

// `text` with control characters and DEL escaped (\n, \t, \x1b...): what a message shows
// of file contents and names, so a hostile file cannot drive the user's terminal.
std::string printable(std::string_view text);

// `text` as valid UTF-8: each byte that starts no well-formed sequence (a Latin-1 name, a
// cut sequence) becomes U+FFFD. What JSON output and formats that require UTF-8 get.
std::string valid_utf8(std::string_view text);

// Shorthands for the common cases.
[[noreturn]] void throw_usage(const std::string& message);
[[noreturn]] void throw_bad_input(const std::string& message, SourceLocation where = {});

}  // namespace mtk
