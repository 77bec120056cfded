#pragma once
// A table of named columns, numbers or text, written as CSV, MAT or HDF5 (docs/formats.md):
// sweep.csv, sweep.mat, sweep.h5. Small tables, written whole.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "cats/io/trajectory_file.hpp"

namespace cats {

struct TableColumn {
  std::string name;
  bool numeric = true;
  std::string unit;                // numeric: its SI unit, or empty when not known
  std::vector<double> numbers;     // numeric: one per row, NaN where the CSV cell is empty
  std::vector<std::string> texts;  // text: one per row, unquoted
  std::vector<std::string> csv;    // every column: the cell as the CSV writes it
};

// Adds one row's cell.
void add_number(TableColumn& column, double value, std::string csv);
void add_text(TableColumn& column, std::string text, std::string csv);

// The CSV: the names, then one line per row.
[[nodiscard]] std::string table_csv(const std::vector<TableColumn>& columns);

// Writes the table to file in MAT v5 or HDF5 (not CSV: table_csv and write_file): a numeric
// column as doubles, a text column as a cell of char (MAT) or variable-length strings (HDF5); the
// columns and units as in a trajectory file (a MAT variable's name is the column's with every
// character other than a letter or digit as '_': pid.kp_v_per_m is pid_kp_v_per_m); incomplete,
// when not empty, as its mark. Throws OutputError.
void write_table(OutputFormat format, const std::filesystem::path& file, const std::vector<TableColumn>& columns,
                 std::string_view incomplete);

}  // namespace cats
