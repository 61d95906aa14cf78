// Reading .npy arrays and .npz archives: see npy.hpp for what is accepted.
#include <mtk/error.hpp>
#include <mtk/npy.hpp>

#include "npy_detail.hpp"

#include <zlib.h>

#include <algorithm>
#include <charconv>
#include <cstring>
#include <limits>

namespace mtk::npy {

using detail::little;

namespace {

Error bad(const std::string& source, const std::string& why) { return Error(ErrorCode::bad_input, why, SourceLocation{source, 0, 0}); }

// The value of `key` in the header's Python dict literal ("'descr': '<f8', ..."), as text.
std::string dict_value(const std::string& header, const std::string& key) {
  const std::size_t at = header.find("'" + key + "'");
  if (at == std::string::npos) return {};
  std::size_t i = header.find(':', at);
  if (i == std::string::npos) return {};
  ++i;
  while (i < header.size() && header[i] == ' ') ++i;
  if (i >= header.size()) return {};
  if (header[i] == '(') {
    const std::size_t end = header.find(')', i);
    return end == std::string::npos ? std::string() : header.substr(i, end - i + 1);
  }
  if (header[i] == '\'') {
    const std::size_t end = header.find('\'', i + 1);
    return end == std::string::npos ? std::string() : header.substr(i + 1, end - i - 1);
  }
  std::size_t end = i;
  while (end < header.size() && header[end] != ',' && header[end] != '}') ++end;
  return header.substr(i, end - i);
}

// One UTF-32 code unit as UTF-8; what is not a character becomes U+FFFD.
void append_utf8(std::string& out, std::uint32_t c) {
  if (c > 0x10ffff || (c >= 0xd800 && c <= 0xdfff)) c = 0xfffd;
  if (c < 0x80) {
    out += static_cast<char>(c);
  } else if (c < 0x800) {
    out += static_cast<char>(0xc0 | (c >> 6));
    out += static_cast<char>(0x80 | (c & 0x3f));
  } else if (c < 0x10000) {
    out += static_cast<char>(0xe0 | (c >> 12));
    out += static_cast<char>(0x80 | ((c >> 6) & 0x3f));
    out += static_cast<char>(0x80 | (c & 0x3f));
  } else {
    out += static_cast<char>(0xf0 | (c >> 18));
    out += static_cast<char>(0x80 | ((c >> 12) & 0x3f));
    out += static_cast<char>(0x80 | ((c >> 6) & 0x3f));
    out += static_cast<char>(0x80 | (c & 0x3f));
  }
}

}  // namespace

std::string Array::shape_text() const {
  std::string text;
  for (std::size_t n : shape) text += (text.empty() ? "" : ", ") + std::to_string(n);
  return "(" + text + (shape.size() == 1 ? ",)" : ")");
}

namespace detail {

std::uint64_t little(const char* p, int bytes) {
  std::uint64_t v = 0;
  for (int k = 0; k < bytes; ++k) v |= static_cast<std::uint64_t>(static_cast<unsigned char>(p[k])) << (8 * k);
  return v;
}

std::int64_t little_signed(const char* p, int bytes) {
  std::uint64_t raw = little(p, bytes);
  if (bytes > 0 && bytes < 8 && (raw >> (8 * bytes - 1)) != 0) raw |= ~std::uint64_t{0} << (8 * bytes);
  return static_cast<std::int64_t>(raw);
}

Header parse_header(std::string_view bytes, const std::string& source) {
  auto fail = [&](const std::string& why) { return bad(source, why); };
  if (bytes.size() < 10 || bytes.substr(0, 6) != std::string_view("\x93NUMPY", 6))
    throw fail("not a NumPy .npy array (no \\x93NUMPY magic)");
  const auto major = static_cast<unsigned char>(bytes[6]);
  std::size_t header_length = 0, offset = 0;
  if (major == 1) {
    header_length = little(bytes.data() + 8, 2);
    offset = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) throw fail("the .npy header is cut short");
    header_length = little(bytes.data() + 8, 4);
    offset = 12;
  } else {
    throw fail(".npy format version " + std::to_string(major) + " (this reads 1 to 3)");
  }
  if (header_length > 1 << 16 || offset + header_length > bytes.size()) throw fail("the .npy header is cut short or implausibly long");
  const std::string header(bytes.substr(offset, header_length));
  Header h;
  h.descr = dict_value(header, "descr");
  h.fortran_order = dict_value(header, "fortran_order") != "False";
  const std::string shape_text = dict_value(header, "shape");
  if (shape_text.size() < 2 || shape_text.front() != '(') throw fail("the .npy header has no shape");
  const char* p = shape_text.data() + 1;
  const char* end = shape_text.data() + shape_text.size() - 1;
  while (p < end) {
    while (p < end && (*p == ' ' || *p == ',')) ++p;
    if (p >= end) break;
    std::size_t n = 0;
    const auto [next, ec] = std::from_chars(p, end, n);
    if (ec != std::errc()) throw fail("the .npy shape " + shape_text + " is not a list of whole numbers");
    p = next;
    h.shape.push_back(n);
  }
  h.data = offset + header_length;
  return h;
}

Array decode(const std::string& descr, const std::vector<std::size_t>& shape, std::string_view data, const std::string& source,
             double budget_bytes) {
  auto fail = [&](const std::string& why) { return bad(source, why); };
  // descr: byte order ('<', '>', '=' native, '|' not applicable), kind, item size.
  Array array;
  array.shape = shape;
  std::size_t item = 0;
  bool swap = false;
  {
    const char order_mark = descr.empty() ? '\0' : descr[0];
    std::size_t n = 0;
    const bool parsed = descr.size() >= 3 && (order_mark == '<' || order_mark == '>' || order_mark == '=' || order_mark == '|') &&
                        std::from_chars(descr.data() + 2, descr.data() + descr.size(), n).ptr == descr.data() + descr.size();
    array.kind = descr.size() >= 2 ? descr[1] : '?';
    const bool number = (array.kind == 'f' && (n == 4 || n == 8)) ||
                        ((array.kind == 'i' || array.kind == 'u') && (n == 1 || n == 2 || n == 4 || n == 8)) ||
                        (array.kind == 'b' && n == 1);
    if (!parsed || !(number || (array.kind == 'U' && n >= 1 && n <= 4096)))
      throw fail("the .npy holds '" + descr + "' values; mtk reads floats (<f4, <f8), integers, booleans and text (<U)");
    swap = order_mark == '>';
    item = array.kind == 'U' ? 4 * n : n;
  }
  std::size_t count = 1;
  for (std::size_t n : shape) {
    if (n != 0 && count > std::numeric_limits<std::size_t>::max() / n) throw fail("the shape " + array.shape_text() + " is too large");
    count *= n;
  }
  if (count > data.size() / item || data.size() != count * item)
    throw fail("the shape " + array.shape_text() + " needs " + std::to_string(count) + " x " + std::to_string(item) +
               " bytes of data, the file holds " + std::to_string(data.size()));
  const double cost =
      array.kind == 'U' ? static_cast<double>(count) * (item + sizeof(std::string)) : static_cast<double>(count) * sizeof(double);
  if (cost > budget_bytes)
    throw fail("the array needs " + std::to_string(static_cast<long long>(cost / 1e6)) +
               " MB, over the memory budget; raise it with --opt max_memory=MB");
  const char* at = data.data();
  if (array.kind == 'U') {
    array.texts.resize(count);
    for (std::size_t i = 0; i < count; ++i) {
      std::string& text = array.texts[i];
      for (std::size_t c = 0; c < item / 4; ++c) {
        char unit[4];
        std::memcpy(unit, at + i * item + 4 * c, 4);
        if (swap) std::reverse(unit, unit + 4);
        const auto code = static_cast<std::uint32_t>(little(unit, 4));
        if (code == 0) break;  // NumPy pads with NULs
        append_utf8(text, code);
      }
    }
    return array;
  }
  array.numbers.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    char cell[8];
    std::memcpy(cell, at + i * item, item);
    if (swap) std::reverse(cell, cell + item);
    double& v = array.numbers[i];
    if (array.kind == 'f' && item == 8) {
      std::memcpy(&v, cell, 8);
    } else if (array.kind == 'f') {
      float f;
      std::memcpy(&f, cell, 4);
      v = f;
    } else {
      v = array.kind == 'i' ? static_cast<double>(little_signed(cell, static_cast<int>(item)))
                            : static_cast<double>(little(cell, static_cast<int>(item)));
    }
  }
  return array;
}

}  // namespace detail

Array read_array(std::string_view bytes, const std::string& source, double budget_bytes) {
  const detail::Header h = detail::parse_header(bytes, source);
  if (h.descr.find('O') != std::string::npos)
    throw bad(source,
              "the .npy holds Python objects (pickled): mtk reads only the dict of arrays np.save writes (as MDM's results.npy), "
              "and this is not one; save the array itself (np.save(path, array))");
  if (h.fortran_order) throw bad(source, "the .npy is in Fortran order; save it in C order (np.ascontiguousarray)");
  return detail::decode(h.descr, h.shape, bytes.substr(h.data), source, budget_bytes);
}

bool holds_objects(std::string_view bytes) {
  try {
    return detail::parse_header(bytes, "").descr.find('O') != std::string::npos;
  } catch (const Error&) {
    return false;
  }
}

bool looks_like_npz(std::string_view head) {
  if (head.size() < 30 || head.substr(0, 4) != std::string_view("PK\x03\x04", 4)) return false;
  const std::size_t name_length = little(head.data() + 26, 2);
  if (30 + name_length > head.size() || name_length < 4) return false;
  return head.substr(30 + name_length - 4, 4) == ".npy";
}

ArchiveReader::ArchiveReader(std::string_view bytes, std::string source, double budget_bytes)
    : bytes_(bytes), source_(std::move(source)), budget_(budget_bytes) {
  auto fail = [&](const std::string& why) { return bad(source_, "not a readable .npz archive: " + why); };
  // The end-of-central-directory record: the last 22 bytes, or before a comment of at most 64 KB.
  if (bytes.size() < 22) throw fail("too short for a ZIP file");
  std::size_t end_at = std::string_view::npos;
  for (std::size_t k = bytes.size() - 22 + 1; k-- > 0 && bytes.size() - k <= 22 + 0xffff;)
    if (little(bytes.data() + k, 4) == 0x06054b50) {
      end_at = k;
      break;
    }
  if (end_at == std::string_view::npos) throw fail("no end of central directory");
  std::uint64_t entries = little(bytes.data() + end_at + 10, 2), directory_size = little(bytes.data() + end_at + 12, 4),
                directory_at = little(bytes.data() + end_at + 16, 4);
  if (entries == 0xffff || directory_size == 0xffffffff || directory_at == 0xffffffff) {
    // ZIP64: a locator just before the record points at the 64-bit record.
    if (end_at < 20 || little(bytes.data() + end_at - 20, 4) != 0x07064b50) throw fail("ZIP64 sizes without a ZIP64 locator");
    const std::uint64_t record = little(bytes.data() + end_at - 20 + 8, 8);
    if (record > bytes.size() || bytes.size() - record < 56 || little(bytes.data() + record, 4) != 0x06064b50)
      throw fail("the ZIP64 end record is missing");
    entries = little(bytes.data() + record + 32, 8);
    directory_size = little(bytes.data() + record + 40, 8);
    directory_at = little(bytes.data() + record + 48, 8);
  }
  if (directory_at > bytes.size() || directory_size > bytes.size() - directory_at)
    throw fail("the central directory lies outside the file");
  if (entries > directory_size / 46) throw fail("more entries than the central directory holds");
  std::size_t at = directory_at;
  const std::size_t directory_end = directory_at + directory_size;
  for (std::uint64_t e = 0; e < entries; ++e) {
    if (directory_end - at < 46 || little(bytes.data() + at, 4) != 0x02014b50) throw fail("a central directory entry is cut short");
    const char* h = bytes.data() + at;
    Entry entry;
    entry.method = static_cast<int>(little(h + 10, 2));
    entry.crc = static_cast<std::uint32_t>(little(h + 16, 4));
    entry.stored_size = little(h + 20, 4);
    entry.size = little(h + 24, 4);
    const std::size_t name_length = little(h + 28, 2), extra_length = little(h + 30, 2), comment_length = little(h + 32, 2);
    entry.offset = little(h + 42, 4);
    if (directory_end - at - 46 < name_length + extra_length + comment_length) throw fail("a central directory entry is cut short");
    std::string name(h + 46, name_length);
    // The ZIP64 extra field holds, in this order, those of the three sizes that read 0xffffffff.
    for (std::size_t x = 0; x + 4 <= extra_length;) {
      const char* field = h + 46 + name_length + x;
      const std::size_t id = little(field, 2), length = little(field + 2, 2);
      if (x + 4 + length > extra_length) throw fail("an extra field of " + name + " is cut short");
      if (id == 1) {
        std::size_t k = 0;
        auto next = [&](std::uint64_t& value) {
          if (value != 0xffffffff) return;
          if (k + 8 > length) throw fail("the ZIP64 field of " + name + " is cut short");
          value = little(field + 4 + k, 8);
          k += 8;
        };
        next(entry.size);
        next(entry.stored_size);
        next(entry.offset);
      }
      x += 4 + length;
    }
    at += 46 + name_length + extra_length + comment_length;
    if (name.size() < 4 || name.compare(name.size() - 4, 4, ".npy") != 0) continue;  // numpy.load skips them too
    if (entry.method != 0 && entry.method != 8)
      throw fail(name + " is compressed with ZIP method " + std::to_string(entry.method) + " (numpy writes 0, stored, or 8, deflate)");
    names_.push_back(name.substr(0, name.size() - 4));
    entries_.push_back(entry);
  }
}

bool ArchiveReader::has(const std::string& name) const { return std::find(names_.begin(), names_.end(), name) != names_.end(); }

Array ArchiveReader::array(const std::string& name) const {
  const auto it = std::find(names_.begin(), names_.end(), name);
  const std::string member = source_ + ": " + name + ".npy";
  if (it == names_.end()) throw bad(source_, "the archive has no array '" + name + "'");
  const Entry& entry = entries_[static_cast<std::size_t>(it - names_.begin())];
  auto fail = [&](const std::string& why) { return bad(member, why); };
  if (entry.offset > bytes_.size() || bytes_.size() - entry.offset < 30 || little(bytes_.data() + entry.offset, 4) != 0x04034b50)
    throw fail("its local header is missing");
  const std::size_t data_at =
      entry.offset + 30 + little(bytes_.data() + entry.offset + 26, 2) + little(bytes_.data() + entry.offset + 28, 2);
  if (data_at > bytes_.size() || entry.stored_size > bytes_.size() - data_at) throw fail("its data run past the end of the file");
  if (static_cast<double>(entry.size) > budget_)
    throw fail("it inflates to " + std::to_string(entry.size / 1000000) + " MB, over the memory budget; raise it with --opt max_memory=MB");
  const std::string_view stored = bytes_.substr(data_at, entry.stored_size);
  std::string inflated;
  std::string_view content = stored;
  if (entry.method == 0) {
    if (entry.size != entry.stored_size) throw fail("a stored member whose two sizes differ");
  } else {
    inflated.resize(entry.size);
    z_stream z{};
    if (inflateInit2(&z, -15) != Z_OK) throw Error(ErrorCode::internal, "zlib: inflateInit2 failed");
    z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(stored.data()));
    z.next_out = reinterpret_cast<Bytef*>(inflated.data());
    std::size_t in_left = stored.size(), out_left = inflated.size();
    int status = Z_OK;
    // In steps a uInt can count; the output never grows past the stated size.
    while (status == Z_OK) {
      const auto in_step = static_cast<uInt>(std::min<std::size_t>(in_left, 1u << 30));
      const auto out_step = static_cast<uInt>(std::min<std::size_t>(out_left, 1u << 30));
      z.avail_in = in_step;
      z.avail_out = out_step;
      status = inflate(&z, Z_NO_FLUSH);
      in_left -= in_step - z.avail_in;
      out_left -= out_step - z.avail_out;
      if (status == Z_OK && in_step == z.avail_in && out_step == z.avail_out) break;  // no progress
      if (status == Z_BUF_ERROR && out_left == 0) break;
    }
    const bool ended = status == Z_STREAM_END;
    inflateEnd(&z);
    if (!ended || out_left != 0) throw fail("its deflated data do not inflate to the " + std::to_string(entry.size) + " bytes it states");
    content = inflated;
  }
  uLong crc = crc32(0, Z_NULL, 0);
  for (std::size_t k = 0; k < content.size(); k += 1u << 30)
    crc = crc32(crc, reinterpret_cast<const Bytef*>(content.data() + k),
                static_cast<uInt>(std::min<std::size_t>(content.size() - k, 1u << 30)));
  if (static_cast<std::uint32_t>(crc) != entry.crc) throw fail("its CRC-32 does not match: the archive is damaged");
  return read_array(content, member, budget_);
}

}  // namespace mtk::npy
