#pragma once
// Numeric CSV tables with a header row. Empty cells and "nan" (any case) are
// NaN ("not observed"); anything else that is not a finite number is an
// InputError naming file, line and column.
#include <string>
#include <vector>

namespace metrobot {

struct CsvTable {
  std::string path;                       ///< source file (for messages)
  std::vector<std::string> header;        ///< column names
  std::vector<std::vector<double>> rows;  ///< rows.size() x header.size()
  std::vector<int> line_of_row;           ///< 1-based source line of each row

  int column(const std::string& name) const;  ///< -1 if absent
  /// Index of `name`, or InputError naming the file and the missing column.
  int require_column(const std::string& name) const;
};

/// Reads a numeric CSV file. Throws InputError on a missing file, ragged rows,
/// duplicate column names or non-numeric cells.
CsvTable read_csv(const std::string& path);
/// Parses CSV text (`source` only names it in messages).
CsvTable parse_csv(const std::string& text, const std::string& source);

/// Formats a table as CSV text (each number in the shortest form that reads
/// back to the same double: 0.15, not 0.14999999999999999; NaN as "nan").
/// The reader accepts '#' comment lines, but result files carry none:
/// provenance goes into a JSON file beside them.
std::string format_csv(const std::vector<std::string>& header, const std::vector<std::vector<double>>& rows);

}  // namespace metrobot
