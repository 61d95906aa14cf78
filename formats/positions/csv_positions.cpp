#include "csv_positions.hpp"

#include <mtk/error.hpp>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <map>

namespace mtk::positions {

namespace {

// One CSV record's fields (RFC 4180: quoted fields, "" for a quote), from `text` at `at`,
// which moves past the record's line end. Throws naming `source`:`line` for an open quote.
std::vector<std::string> record(std::string_view text, std::size_t& at, const std::string& source, std::size_t line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (; at < text.size(); ++at) {
    const char c = text[at];
    if (quoted) {
      if (c == '"' && at + 1 < text.size() && text[at + 1] == '"') {
        fields.back() += '"';
        ++at;
      } else if (c == '"') {
        quoted = false;
      } else {
        fields.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
    } else if (c == '\n') {
      ++at;
      break;
    } else if (c != '\r') {
      fields.back() += c;
    }
  }
  if (quoted) throw Error(ErrorCode::bad_input, "a quoted field is not closed", SourceLocation{source, static_cast<int>(line), 0});
  return fields;
}

bool number(const std::string& text, double& out) {
  const char* begin = text.data();
  const char* end = begin + text.size();
  while (begin < end && *begin == ' ') ++begin;
  if (begin < end && *begin == '+') ++begin;
  const auto [p, ec] = std::from_chars(begin, end, out);
  return ec == std::errc() && p == end;
}

}  // namespace

bool looks_like_positions_csv(std::string_view head) {
  const std::size_t line_end = head.find('\n');
  const std::string_view first = head.substr(0, line_end);
  return first.rfind("time,", 0) == 0 && first.find(".x,") != std::string_view::npos;
}

CsvPositions read_positions_csv(const InputSource& source, const std::string& hierarchy, double budget_bytes) {
  const std::string_view text = source.bytes();
  auto fail = [&](const std::string& why, std::size_t line) {
    return Error(ErrorCode::bad_input, why, SourceLocation{source.name(), static_cast<int>(line), 0});
  };
  std::size_t at = 0, line = 1;
  const std::vector<std::string> header = record(text, at, source.name(), line);
  if (header.empty() || header[0] != "time")
    throw fail("the first column is not 'time' (mtk's positions CSV begins time,<Joint>.x,...)", 1);
  // Joints: each run of <name>.x, <name>.y, <name>.z; other columns (rotations, contacts) skipped.
  CsvPositions out;
  std::vector<std::size_t> column;  // the .x column of each joint
  for (std::size_t k = 1; k + 2 < header.size(); ++k) {
    const std::string& h = header[k];
    if (h.size() < 3 || h.compare(h.size() - 2, 2, ".x") != 0) continue;
    const std::string name = h.substr(0, h.size() - 2);
    if (header[k + 1] != name + ".y" || header[k + 2] != name + ".z") continue;
    out.names.push_back(name);
    column.push_back(k);
    k += 2;
  }
  if (out.names.empty()) throw fail("no joint has <name>.x, <name>.y and <name>.z columns", 1);
  // Rows: each must have the header's width; the memory is checked before it is taken.
  std::size_t rows = 0;
  for (std::size_t k = at; k < text.size(); ++k)
    if (text[k] == '\n' || (k + 1 == text.size() && text[k] != '\n')) ++rows;
  if (static_cast<double>(rows) * static_cast<double>(out.names.size()) * sizeof(Vec3) > budget_bytes)
    throw fail(std::to_string(rows) + " rows of " + std::to_string(out.names.size()) +
                   " joints, over the memory budget; raise it with --opt max_memory=MB",
               0);
  out.points.reserve(rows * out.names.size());
  double first_time = 0, last_time = 0;
  while (at < text.size()) {
    ++line;
    const std::vector<std::string> fields = record(text, at, source.name(), line);
    if (fields.size() == 1 && fields[0].empty()) continue;  // a blank line
    if (fields.size() != header.size())
      throw fail("the row has " + std::to_string(fields.size()) + " fields, the header " + std::to_string(header.size()), line);
    double t = 0;
    if (!number(fields[0], t) || !std::isfinite(t)) throw fail("the time '" + fields[0] + "' is not a number", line);
    if (out.frames == 0)
      first_time = t;
    else if (!(t > last_time))
      throw fail("the time " + fields[0] + " does not follow the row before", line);
    last_time = t;
    for (std::size_t j = 0; j < column.size(); ++j) {
      Vec3 p;
      for (int a = 0; a < 3; ++a) {
        const std::string& field = fields[column[j] + static_cast<std::size_t>(a)];
        if (field.empty() || field == "nan" || field == "NaN") {
          p[a] = std::nan("");  // a missing point: filled in time
        } else if (!number(field, p[a])) {
          throw fail("column " + header[column[j] + static_cast<std::size_t>(a)] + ": '" + field + "' is not a number", line);
        }
      }
      out.points.push_back(p);
    }
    ++out.frames;
  }
  if (out.frames == 0) throw fail("the CSV has a header and no rows", 1);
  if (out.frames > 1) {
    out.fps = (out.frames - 1) / (last_time - first_time);
    if (std::abs(out.fps - std::round(out.fps)) < 1e-3 * out.fps) out.fps = std::round(out.fps);  // times printed to 6 digits
  }

  // The hierarchy: the file named, or the one mtk writes beside the CSV.
  std::string path = hierarchy;
  if (path.empty() && source.path()) {
    const std::filesystem::path beside = source.path()->parent_path() / (source.path()->stem().string() + "_hierarchy.csv");
    if (std::filesystem::exists(beside)) path = beside.string();
  }
  if (path.empty()) return out;
  const InputSource file = InputSource::from_file(path);
  const std::string_view h = file.bytes();
  std::size_t hat = 0, hline = 1;
  const std::vector<std::string> columns = record(h, hat, file.name(), hline);
  if (columns.size() < 2 || columns[0] != "joint" || columns[1] != "parent")
    throw Error(ErrorCode::bad_input, "not mtk's hierarchy CSV (its header begins joint,parent)", SourceLocation{file.name(), 1, 0});
  std::map<std::string, std::string> parent_of;
  while (hat < h.size()) {
    ++hline;
    const std::vector<std::string> fields = record(h, hat, file.name(), hline);
    if (fields.size() == 1 && fields[0].empty()) continue;
    if (fields.size() < 2)
      throw Error(ErrorCode::bad_input, "a row without a parent column", SourceLocation{file.name(), static_cast<int>(hline), 0});
    parent_of[fields[0]] = fields[1];
  }
  Layout layout;
  layout.name = "file's own";
  layout.names = out.names;
  for (const std::string& name : out.names) {
    const auto it = parent_of.find(name);
    if (it == parent_of.end())
      throw Error(ErrorCode::bad_input, "joint " + name + " of " + source.name() + " is not in the hierarchy",
                  SourceLocation{file.name(), 0, 0});
    int parent = -1;
    if (!it->second.empty()) {
      for (std::size_t k = 0; k < out.names.size(); ++k)
        if (out.names[k] == it->second) parent = static_cast<int>(k);
      if (parent < 0)
        throw Error(ErrorCode::bad_input, "joint " + name + "'s parent " + it->second + " has no columns in " + source.name(),
                    SourceLocation{file.name(), 0, 0});
    }
    layout.parents.push_back(parent);
  }
  out.layout = std::move(layout);
  out.hierarchy_file = file.name();
  return out;
}

}  // namespace mtk::positions
