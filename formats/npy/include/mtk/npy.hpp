#pragma once
// NumPy's .npy format (numpy.lib.format) and .npz archives (a ZIP of .npy members, as
// numpy.savez and savez_compressed write them): a writer, shared by the npz exporter and
// the VRNN's `mtk features -o OUT.npy`, and a reader, used by the positions importer.
// The reader never unpickles: an array of Python objects is refused, so a file cannot run
// code, and every size is checked against the bytes present and a memory budget first.

#include <cstdint>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

namespace mtk::npy {

// Magic, version, header length and the header dict, padded with spaces so the array data
// start at a multiple of 64 bytes. `descr` is NumPy's type string ("<f8", "<i4", "<U12").
std::string header(const std::string& descr, const std::vector<std::size_t>& shape);

// Builds a .npz archive member by member, then writes it in one go. Members are stored
// (numpy.savez) or deflated (numpy.savez_compressed); every timestamp is 1980-01-01, so the
// same clip always gives the same bytes.
class ArchiveWriter {
 public:
  explicit ArchiveWriter(bool compress) : compress_(compress) {}
  // `name` without ".npy"; `data` is the array's bytes in C order.
  void add(const std::string& name, const std::string& descr, const std::vector<std::size_t>& shape, const void* data, std::size_t bytes);
  // Doubles as "<f8".
  void add_doubles(const std::string& name, const std::vector<std::size_t>& shape, const std::vector<double>& values);
  // UTF-8 texts as one fixed-width "<U{n}" array of UTF-32 (a malformed byte becomes
  // U+FFFD); `scalar`: a 0-d array holding texts[0].
  void add_texts(const std::string& name, const std::vector<std::string>& texts, bool scalar = false);
  // Throws Error(usage) when the archive would need ZIP64 (a member or the whole over 4 GB).
  void write(std::ostream& out) const;

 private:
  struct Member {
    std::string name;
    std::string stored;  // the member's bytes as they go into the archive
    std::uint32_t crc = 0;
    std::uint64_t size = 0;  // uncompressed
  };
  bool compress_;
  std::vector<Member> members_;
};

// One array read from a .npy: numbers (floats, integers, booleans) as doubles, or text.
struct Array {
  char kind = 'f';  // NumPy's kind: 'f' float, 'i' signed, 'u' unsigned, 'b' bool, 'U' text
  std::vector<std::size_t> shape;
  std::vector<double> numbers;     // C order, for every kind but 'U'
  std::vector<std::string> texts;  // C order, UTF-8, for 'U'
  std::size_t size() const { return kind == 'U' ? texts.size() : numbers.size(); }
  std::string shape_text() const;  // "(4, 22, 3)", as NumPy prints it
};

// Parses the bytes of one .npy (format 1-3, C order; little- or big-endian numbers of 1-8
// bytes, booleans, "<U" text). `source` names the file in messages; `budget_bytes` bounds
// what the parsed array may take. Throws Error(bad_input) naming the file, and what it
// found, for anything else.
Array read_array(std::string_view bytes, const std::string& source, double budget_bytes);

// The members of a .npz archive (stored or deflated, ZIP64 as numpy.savez writes it),
// read on demand. Sizes come from the central directory, are checked against the file and
// the budget before anything is inflated, and inflating stops at the stated size (a
// "zip bomb" is refused, not expanded); each member's CRC-32 is checked.
class ArchiveReader {
 public:
  ArchiveReader(std::string_view bytes, std::string source, double budget_bytes);
  const std::vector<std::string>& names() const { return names_; }  // without ".npy"
  bool has(const std::string& name) const;
  Array array(const std::string& name) const;  // throws Error(bad_input) if absent

 private:
  struct Entry {
    std::uint64_t offset = 0, stored_size = 0, size = 0;
    std::uint32_t crc = 0;
    int method = 0;
  };
  std::string_view bytes_;
  std::string source_;
  double budget_;
  std::vector<std::string> names_;
  std::vector<Entry> entries_;
};

// What np.save(path, {"motion": ..., "text": [...]}) writes, as MDM's results.npy: a dict
// pickled inside an object array. It is read by a restricted unpickler that builds
// NumPy arrays and dtypes, numbers, text, lists, tuples and dicts, and calls nothing: any
// other global the pickle names is refused, named. The dict's arrays, numbers and lists
// of text come back by key; other values are left out.
struct PickledDict {
  std::vector<std::pair<std::string, Array>> arrays;
  std::vector<std::pair<std::string, double>> numbers;
  std::vector<std::pair<std::string, std::vector<std::string>>> texts;
  const Array* array(const std::string& key) const;
  const std::vector<std::string>* text(const std::string& key) const;
};
// True for a .npy whose values are Python objects (descr 'O').
bool holds_objects(std::string_view bytes);
PickledDict read_pickled_dict(std::string_view bytes, const std::string& source, double budget_bytes);

// True for bytes that begin as a ZIP archive whose first member is a .npy.
bool looks_like_npz(std::string_view head);

}  // namespace mtk::npy
