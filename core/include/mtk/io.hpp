#pragma once
// Where importers read from and exporters write to. Both wrap either files or memory, so
// tests and fuzzers drive exactly the code path the command line uses.

#include <mtk/diagnostics.hpp>  // the I/O calls report through it

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

namespace mtk {

class InputSource {
 public:
  // Maps a regular file, or reads a pipe (at most max_pipe_bytes); "-" is standard input.
  // Devices are refused. Throws Error(io) naming the file.
  static InputSource from_file(const std::filesystem::path& path);
  // Copies `data`; `name` is what messages call it.
  static InputSource from_memory(std::string_view data, std::string name);

  // What a pipe or standard input may hold: a stream that does not end (a FIFO fed from
  // /dev/zero) must not grow without bound.
  static constexpr std::size_t max_pipe_bytes = std::size_t{1} << 30;
  // What a regular file whose size is stated as 0 may hold (/proc and /sys files stream).
  static constexpr std::size_t max_unsized_file_bytes = std::size_t{16} << 20;

  std::string_view bytes() const;
  std::string_view head(std::size_t max_bytes = 4096) const;
  const std::string& name() const;
  const std::optional<std::filesystem::path>& path() const;  // set for files
  std::string extension() const;                             // lower-case, without the dot; empty if none

  // Hint that bytes [begin, end) will not be read again: a mapped file gives those pages
  // back, so a large file does not stay resident while its parsed form is built.
  void release(std::size_t begin, std::size_t end) const;

  // True when the mapped file was cut short by another program while it was read: the
  // bytes past the new end read as zeros (instead of SIGBUS ending the process), and what
  // was made of them must not be used. Registry::read checks it.
  bool cut_short_while_read() const;

 private:
  struct State;
  std::shared_ptr<State> state_;
};

// True for "-", which names standard input or output.
bool is_standard_stream(const std::filesystem::path& path);

class OutputSink {
 public:
  virtual ~OutputSink() = default;
  virtual std::ostream& stream() = 0;  // the main output
  // A further file written with the main one (a hierarchy table, a .bin buffer...), given
  // by path; it appears and disappears together with the main output.
  virtual std::ostream& sibling(const std::filesystem::path& path) = 0;
  virtual const std::filesystem::path& path() const = 0;  // the main output's path (for messages, sibling names)
};

// Writes a regular file (or a symlink's target) through a temporary file beside it,
// created exclusively (O_EXCL, never through a planted link) with the replaced file's
// permissions; commit() renames every temporary into place. Until then nothing at the
// targets changes; if commit() fails half way, what was replaced is put back; if it never
// happens, the temporaries are removed. FIFOs, devices and "-" (standard output) cannot be
// replaced: their bytes are held and written to them at commit(). Missing folders on the
// way to an output are created (and removed again if the write is never committed).
class FileOutputSink : public OutputSink {
 public:
  explicit FileOutputSink(std::filesystem::path path);
  ~FileOutputSink() override;
  FileOutputSink(const FileOutputSink&) = delete;
  FileOutputSink& operator=(const FileOutputSink&) = delete;

  std::ostream& stream() override;
  std::ostream& sibling(const std::filesystem::path& path) override;
  const std::filesystem::path& path() const override { return path_; }
  // Flushes and closes the temporaries (no file descriptor stays open), reporting a failed
  // write with its reason; commit() calls it too. Many sinks can wait for commit this way.
  void finish();
  void commit();  // throws Error(io) naming the file

 private:
  struct Pending;
  Pending& open(const std::filesystem::path& target);
  std::filesystem::path path_;
  std::vector<std::unique_ptr<Pending>> pending_;
  std::vector<std::filesystem::path> created_folders_;  // made for the outputs; removed again if never committed
  bool committed_ = false;
};

// Installs SIGINT, SIGTERM and SIGHUP handlers that remove every temporary file of every
// FileOutputSink not yet committed, then end the process as the signal would have.
void remove_temporaries_on_signals();

class MemoryOutputSink : public OutputSink {
 public:
  explicit MemoryOutputSink(std::filesystem::path path = "memory.out") : path_(std::move(path)) {}
  std::ostream& stream() override { return main_; }
  std::ostream& sibling(const std::filesystem::path& path) override { return siblings_[path.string()]; }
  const std::filesystem::path& path() const override { return path_; }

  std::string text() const { return main_.str(); }
  std::string sibling_text(const std::filesystem::path& path) const;

 private:
  std::filesystem::path path_;
  std::ostringstream main_;
  std::map<std::string, std::ostringstream> siblings_;
};

// A path's extension, lower-case, without the dot ("Walk.BVH" -> "bvh"); empty if none.
std::string lower_extension(const std::filesystem::path& path);

// Reads a whole small file (skeletons, maps); throws Error(io) naming it.
std::string read_text_file(const std::filesystem::path& path);

}  // namespace mtk
