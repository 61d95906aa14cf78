#pragma once
// Reference points for `mtk bench`: a peer importer (Assimp) and the ceiling of number
// parsing (a bare std::from_chars scan), plus the process memory probes.

#include <cstddef>
#include <string>
#include <string_view>

namespace mtk::bench {

// Seconds for Assimp's aiImportFile(path, 0) (no post-processing; the library loaded at
// run time, not linked). Returns a negative value and fills `error` if Assimp cannot read
// the file or is not there.
double assimp_read_seconds(const std::string& path, std::string& error);

// True if Assimp has an importer for this file's extension.
bool assimp_reads_extension(const std::string& path);

// Seconds to parse every number in `bytes` with std::from_chars, skipping other bytes.
double from_chars_scan_seconds(std::string_view bytes, std::size_t& numbers);

// Resident memory of this process, in bytes (/proc/self/status VmRSS and VmHWM).
long current_rss_bytes();
long peak_rss_bytes();
void reset_peak_rss();  // writes 5 to /proc/self/clear_refs (Linux)

}  // namespace mtk::bench
