#include <mtk/npy.hpp>

#include <mtk/error.hpp>

#include <zlib.h>

#include <algorithm>
#include <limits>

namespace mtk::npy {

std::string header(const std::string& descr, const std::vector<std::size_t>& shape) {
  std::string dims;  // as Python writes a tuple: "", "3,", "2, 3"
  for (std::size_t k = 0; k < shape.size(); ++k) dims += (k ? ", " : "") + std::to_string(shape[k]);
  if (shape.size() == 1) dims += ",";
  std::string dict = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': (" + dims + "), }";
  const std::size_t total = 10 + dict.size() + 1;
  dict.append((64 - total % 64) % 64, ' ');
  dict += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);
  out += static_cast<char>(dict.size() & 0xff);
  out += static_cast<char>(dict.size() >> 8);
  return out + dict;
}

namespace {

void put16(std::string& out, std::uint32_t v) {
  out += static_cast<char>(v & 0xff);
  out += static_cast<char>((v >> 8) & 0xff);
}
void put32(std::string& out, std::uint32_t v) {
  put16(out, v & 0xffff);
  put16(out, v >> 16);
}

// Raw deflate (no zlib wrapper), as ZIP's method 8 stores it.
std::string deflate_raw(const std::string& in) {
  z_stream z{};
  if (deflateInit2(&z, Z_DEFAULT_COMPRESSION, Z_DEFLATED, -15, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    throw Error(ErrorCode::internal, "zlib: deflateInit2 failed");
  std::string out(deflateBound(&z, static_cast<uLong>(in.size())), '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  z.avail_in = static_cast<uInt>(in.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  const int status = deflate(&z, Z_FINISH);
  out.resize(z.total_out);
  deflateEnd(&z);
  if (status != Z_STREAM_END) throw Error(ErrorCode::internal, "zlib: deflate did not finish");
  return out;
}

constexpr std::uint64_t zip32_limit = std::numeric_limits<std::uint32_t>::max();

// UTF-8 to the UTF-32 code units NumPy's "<U" strings hold; a malformed byte becomes U+FFFD.
std::u32string utf32(const std::string& text) {
  std::u32string out;
  for (std::size_t i = 0; i < text.size();) {
    const auto byte = static_cast<unsigned char>(text[i]);
    const int length = byte < 0x80 ? 1 : (byte >> 5) == 0x6 ? 2 : (byte >> 4) == 0xe ? 3 : (byte >> 3) == 0x1e ? 4 : 0;
    char32_t code = length == 1 ? byte : length == 2 ? byte & 0x1f : length == 3 ? byte & 0x0f : byte & 0x07;
    bool valid = length > 0 && i + static_cast<std::size_t>(length) <= text.size();
    for (int k = 1; valid && k < length; ++k) {
      const auto next = static_cast<unsigned char>(text[i + static_cast<std::size_t>(k)]);
      valid = (next & 0xc0) == 0x80;
      code = (code << 6) | (next & 0x3f);
    }
    out += valid ? code : U'\uFFFD';
    i += valid ? static_cast<std::size_t>(length) : 1;
  }
  return out;
}

}  // namespace

void ArchiveWriter::add_doubles(const std::string& name, const std::vector<std::size_t>& shape, const std::vector<double>& values) {
  add(name, "<f8", shape, values.data(), values.size() * sizeof(double));
}

// Little-endian UTF-32, as x86 stores it.
void ArchiveWriter::add_texts(const std::string& name, const std::vector<std::string>& texts, bool scalar) {
  std::vector<std::u32string> wide;
  std::size_t width = 1;
  for (const auto& t : texts) width = std::max(width, wide.emplace_back(utf32(t)).size());
  std::vector<char32_t> cells(width * wide.size(), U'\0');
  for (std::size_t k = 0; k < wide.size(); ++k)
    std::copy(wide[k].begin(), wide[k].end(), cells.begin() + static_cast<std::ptrdiff_t>(k * width));
  std::vector<std::size_t> shape;
  if (!scalar) shape.push_back(texts.size());
  add(name, "<U" + std::to_string(width), shape, cells.data(), cells.size() * sizeof(char32_t));
}

void ArchiveWriter::add(const std::string& name, const std::string& descr, const std::vector<std::size_t>& shape, const void* data,
                        std::size_t bytes) {
  std::string member = header(descr, shape);
  if (member.size() + bytes > zip32_limit)
    throw Error(ErrorCode::usage,
                "the array " + name + " needs " + std::to_string((member.size() + bytes) >> 20) +
                    " MB, over the 4 GB a .npz member can hold here; export fewer frames (--filter trim) or to another format");
  member.append(static_cast<const char*>(data), bytes);
  Member m;
  m.name = name + ".npy";
  m.size = member.size();
  m.crc = static_cast<std::uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(member.data()), static_cast<uInt>(member.size())));
  m.stored = compress_ ? deflate_raw(member) : std::move(member);
  members_.push_back(std::move(m));
}

void ArchiveWriter::write(std::ostream& out) const {
  const std::uint32_t dos_time = 0, dos_date = (0 << 9) | (1 << 5) | 1;  // 1980-01-01 00:00
  const std::uint32_t method = compress_ ? 8 : 0;
  std::string central;
  std::uint64_t offset = 0;
  for (const Member& m : members_) {
    // The fields both headers share, from "version needed" to "extra field length".
    std::string shared;
    put16(shared, 20);  // version needed: 2.0 (deflate)
    put16(shared, 0);   // flags
    put16(shared, method);
    put16(shared, dos_time);
    put16(shared, dos_date);
    put32(shared, m.crc);
    put32(shared, static_cast<std::uint32_t>(m.stored.size()));
    put32(shared, static_cast<std::uint32_t>(m.size));
    put16(shared, static_cast<std::uint32_t>(m.name.size()));
    put16(shared, 0);  // extra field length

    std::string local;
    put32(local, 0x04034b50);
    local += shared + m.name;

    put32(central, 0x02014b50);
    put16(central, 20);  // made by: 2.0, MS-DOS attributes
    central += shared;
    put16(central, 0);  // comment
    put16(central, 0);  // disk
    put16(central, 0);  // internal attributes
    put32(central, 0);  // external attributes
    put32(central, static_cast<std::uint32_t>(offset));
    central += m.name;

    out.write(local.data(), static_cast<std::streamsize>(local.size()));
    out.write(m.stored.data(), static_cast<std::streamsize>(m.stored.size()));
    offset += local.size() + m.stored.size();
    if (offset > zip32_limit)
      throw Error(ErrorCode::usage, "the .npz archive would exceed 4 GB; export fewer frames (--filter trim) or to another format");
  }
  std::string end;
  put32(end, 0x06054b50);
  put16(end, 0);
  put16(end, 0);
  put16(end, static_cast<std::uint32_t>(members_.size()));
  put16(end, static_cast<std::uint32_t>(members_.size()));
  put32(end, static_cast<std::uint32_t>(central.size()));
  put32(end, static_cast<std::uint32_t>(offset));
  put16(end, 0);  // comment
  out.write(central.data(), static_cast<std::streamsize>(central.size()));
  out.write(end.data(), static_cast<std::streamsize>(end.size()));
}

}  // namespace mtk::npy
