#pragma once
// Where importers read from and exporters write to. Both wrap either files or memory, so
// tests and fuzzers drive exactly the code path the command line uses.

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
  // Maps (or, for pipes, reads) the whole file. Throws Error(io) naming the file.
  static InputSource from_file(const std::filesystem::path& path);
  // Copies `data`; `name` is what messages call it.
  static InputSource from_memory(std::string_view data, std::string name);

  std::string_view bytes() const;
  std::string_view head(std::size_t max_bytes = 4096) const;
  const std::string& name() const;
  const std::optional<std::filesystem::path>& path() const;  // set for files
  std::string extension() const;  // lower-case, without the dot; empty if none

  // Hint that bytes [begin, end) will not be read again: a mapped file gives those pages
  // back, so a large file does not stay resident while its parsed form is built.
  void release(std::size_t begin, std::size_t end) const;

 private:
  struct State;
  std::shared_ptr<State> state_;
};

class OutputSink {
 public:
  virtual ~OutputSink() = default;
  virtual std::ostream& stream() = 0;  // the main output
  // A further file written with the main one (a hierarchy table, a .bin buffer...), given
  // by path; it appears and disappears together with the main output.
  virtual std::ostream& sibling(const std::filesystem::path& path) = 0;
  virtual const std::filesystem::path& path() const = 0;  // the main output's path (for messages, sibling names)
};

// Writes into temporary files beside the targets; commit() renames them all into place.
// Until then nothing at the target paths changes, and if commit() never happens the
// temporaries are removed: a failed export never leaves a partial or clobbered file.
class FileOutputSink : public OutputSink {
 public:
  explicit FileOutputSink(std::filesystem::path path);
  ~FileOutputSink() override;
  FileOutputSink(const FileOutputSink&) = delete;
  FileOutputSink& operator=(const FileOutputSink&) = delete;

  std::ostream& stream() override;
  std::ostream& sibling(const std::filesystem::path& path) override;
  const std::filesystem::path& path() const override { return path_; }
  void commit();  // throws Error(io) naming the file

 private:
  struct Pending;
  Pending& open(const std::filesystem::path& target);
  std::filesystem::path path_;
  std::vector<std::unique_ptr<Pending>> pending_;
  bool committed_ = false;
};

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

// Warnings that do not stop an operation (e.g. "file has more motion lines than declared").
class Diagnostics {
 public:
  virtual ~Diagnostics() = default;
  virtual void warning(const std::string& message) = 0;
  // Something the user should know that is not a problem (a fit error, a skipped file).
  virtual void note(const std::string& message) { (void)message; }
};

class CollectedDiagnostics : public Diagnostics {
 public:
  void warning(const std::string& message) override { warnings.push_back(message); }
  void note(const std::string& message) override { notes.push_back(message); }
  std::vector<std::string> warnings, notes;
};

// A path's extension, lower-case, without the dot ("Walk.BVH" -> "bvh"); empty if none.
std::string lower_extension(const std::filesystem::path& path);

// Reads a whole small file (skeletons, maps); throws Error(io) naming it.
std::string read_text_file(const std::filesystem::path& path);

}  // namespace mtk
