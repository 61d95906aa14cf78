#pragma once
// NumPy's .npy format 1.0 (numpy.lib.format): the header before an array's bytes, and a
// writer for .npz archives (a ZIP of .npy members, as numpy.savez writes them). Shared by
// the npz exporter and the VRNN's `mtk features -o OUT.npy` (the library mtk_npy).

#include <cstdint>
#include <ostream>
#include <string>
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

}  // namespace mtk::npy
