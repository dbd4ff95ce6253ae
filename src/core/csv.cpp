#include "metrobot/core/csv.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/strings.hpp"

namespace metrobot {
namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      out.push_back(trim(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(trim(cur));
  return out;
}

bool is_nan_token(const std::string& s) {
  if (s.empty()) return true;
  if (s.size() != 3 && s.size() != 4) return false;
  const std::string l = lower(s);
  return l == "nan" || l == "-nan" || l == "+nan";
}

}  // namespace

int CsvTable::column(const std::string& name) const {
  for (size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return static_cast<int>(i);
  return -1;
}

int CsvTable::require_column(const std::string& name) const {
  int c = column(name);
  if (c < 0) throw InputError(path, 1, name, "required column is missing from the header");
  return c;
}

CsvTable parse_csv(const std::string& text, const std::string& source) {
  CsvTable t;
  t.path = source;
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++lineno;
    std::string s = trim(line);
    if (s.empty() || s[0] == '#') continue;
    auto cells = split(s);
    if (!have_header) {
      std::set<std::string> seen;
      for (auto& c : cells) {
        if (c.empty()) throw InputError(source, lineno, "header", "empty column name");
        if (!seen.insert(c).second) throw InputError(source, lineno, c, "duplicate column name");
      }
      t.header = cells;
      have_header = true;
      continue;
    }
    if (cells.size() != t.header.size())
      throw InputError(source, lineno, "row",
                       fmt::format("expected {} columns as in the header, found {}", t.header.size(), cells.size()));
    std::vector<double> row(cells.size());
    for (size_t i = 0; i < cells.size(); ++i) {
      const std::string& c = cells[i];
      if (is_nan_token(c)) {
        row[i] = std::numeric_limits<double>::quiet_NaN();
        continue;
      }
      double v = 0;
      const char* b = c.data();
      const char* e = c.data() + c.size();
      if (*b == '+') ++b;
      auto [p, ec] = std::from_chars(b, e, v);
      if (ec != std::errc() || p != e || !std::isfinite(v))
        throw InputError(source, lineno, t.header[i], "not a finite number", c);
      row[i] = v;
    }
    t.rows.push_back(std::move(row));
    t.line_of_row.push_back(lineno);
  }
  if (!have_header) throw InputError(source, 0, "header", "file is empty: expected a header row");
  return t;
}

CsvTable read_csv(const std::string& path) { return parse_csv(read_text_file(path), path); }

std::string format_csv(const std::vector<std::string>& header, const std::vector<std::vector<double>>& rows) {
  std::string out;
  for (size_t i = 0; i < header.size(); ++i) out += (i ? "," : "") + header[i];
  out += "\n";
  for (const auto& r : rows) {
    for (size_t i = 0; i < r.size(); ++i) {
      if (i) out += ",";
      if (std::isnan(r[i]))
        out += "nan";
      else
        out += fmt::format("{}", r[i]);  // shortest form that reads back to the same double
    }
    out += "\n";
  }
  return out;
}

}  // namespace metrobot
