#pragma once
// Splitting the body of a text file into chunks that can be parsed on separate threads,
// each starting at a record boundary with its record index and line number known.

#include <cstring>
#include <string_view>
#include <vector>

namespace mtk {

struct TextChunk {
  std::size_t begin = 0;  // byte offset of the chunk's first line
  std::size_t end = 0;    // one past its last byte
  int first_record = 0;   // index of the first record that starts in the chunk
  int first_line = 1;     // line number of `begin`
};

struct RecordCount {
  std::vector<TextChunk> chunks;
  int records = 0;  // records in [begin, end of text)
};

// How many chunks `bytes` of text are worth on `threads` threads: a thread costs more than
// it saves below a few hundred kilobytes.
inline std::size_t chunk_count(std::size_t bytes, int threads) {
  constexpr std::size_t min_bytes_per_thread = std::size_t{256} << 10;
  std::size_t parts = threads < 1 ? 1 : threads > 8 ? 8 : static_cast<std::size_t>(threads);
  std::size_t affordable = bytes / min_bytes_per_thread;
  return affordable < 1 ? 1 : (parts < affordable ? parts : affordable);
}

// Counts the records of text[begin..] (a record starts on each line for which
// `is_record_start(line)` holds; lines exclude their '\n') and cuts the text into at most
// `parts` chunks of similar size, each beginning on a record's first line.
template <class IsRecordStart>
RecordCount split_records(std::string_view text, std::size_t begin, int first_line, std::size_t parts, IsRecordStart&& is_record_start) {
  RecordCount out;
  if (parts < 1) parts = 1;
  const std::size_t size = text.size();
  std::size_t next_cut = begin + (size - begin) / parts;
  std::size_t offset = begin;
  int line = first_line;
  out.chunks.push_back({begin, size, 0, first_line});
  while (offset < size) {
    const void* nl = std::memchr(text.data() + offset, '\n', size - offset);
    const std::size_t stop = nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - text.data()) : size;
    if (is_record_start(text.substr(offset, stop - offset))) {
      if (offset >= next_cut && out.chunks.size() < parts && out.records > out.chunks.back().first_record) {
        out.chunks.back().end = offset;
        out.chunks.push_back({offset, size, out.records, line});
        next_cut = begin + (size - begin) * out.chunks.size() / parts;
      }
      ++out.records;
    }
    offset = stop + 1;
    ++line;
  }
  return out;
}

}  // namespace mtk
