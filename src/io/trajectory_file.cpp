#include "cats/io/trajectory_file.hpp"

#include <cerrno>

#include "cats/io/csv_writer.hpp"
#include "cats/io/h5_writer.hpp"
#include "cats/io/mat_writer.hpp"
#include "cats/io/table_file.hpp"

namespace cats {

const NameTable<OutputFormat>& output_format_names() {
  static const NameTable<OutputFormat> kNames = {
      {"csv", OutputFormat::csv}, {"mat", OutputFormat::mat}, {"h5", OutputFormat::h5}};
  return kNames;
}

std::string output_file_name(std::string_view stem, OutputFormat format) {
  return std::string(stem) + "." + std::string(enum_name(output_format_names(), format));
}

std::unique_ptr<TrajectoryFile> open_trajectory_file(OutputFormat format, const std::filesystem::path& file) {
  switch (format) {
    case OutputFormat::mat:
      return std::make_unique<MatTrajectoryWriter>(file);
    case OutputFormat::h5:
      return std::make_unique<H5TrajectoryWriter>(file);
    case OutputFormat::csv:
      break;
  }
  return std::make_unique<CsvTrajectoryWriter>(file);
}

void add_number(TableColumn& column, double value, std::string csv) {
  column.numbers.push_back(value);
  column.csv.push_back(std::move(csv));
}

void add_text(TableColumn& column, std::string text, std::string csv) {
  column.texts.push_back(std::move(text));
  column.csv.push_back(std::move(csv));
}

std::string table_csv(const std::vector<TableColumn>& columns) {
  std::string text;
  for (std::size_t c = 0; c < columns.size(); ++c) text += (c ? "," : "") + columns[c].name;
  text += '\n';
  const std::size_t rows = columns.empty() ? 0 : columns.front().csv.size();
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t c = 0; c < columns.size(); ++c) {
      if (c) text += ',';
      text += columns[c].csv[r];
    }
    text += '\n';
  }
  return text;
}

void write_table(OutputFormat format, const std::filesystem::path& file, const std::vector<TableColumn>& columns,
                 std::string_view incomplete) {
  switch (format) {
    case OutputFormat::mat:
      write_mat_table(file, columns, incomplete);
      return;
    case OutputFormat::h5:
      write_h5_table(file, columns, incomplete);
      return;
    case OutputFormat::csv:
      break;
  }
  throw OutputError(file, "write_table writes MAT and HDF5 only (CSV: table_csv)", EINVAL);
}

}  // namespace cats
