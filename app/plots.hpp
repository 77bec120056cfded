#pragma once
// Figures drawn by gnuplot from the CSV files cats writes. The script is kept beside the
// figures (figures.gp) so a user can restyle them and rerun gnuplot.
#include <filesystem>
#include <string>
#include <vector>

namespace cats::cli {

struct Series {
  std::filesystem::path csv;  // a file with a header row
  std::string x;              // gnuplot expression of columns, e.g. column("t_s")
  std::string y;
  std::string title;
  std::string style = "lines lw 1.5";
  bool right_axis = false;
};

struct Figure {
  std::string name;  // file stem: name.png and name.svg
  std::string title;
  std::string xlabel;
  std::string ylabel;
  std::string y2label;  // non-empty: a right axis for series with right_axis
  bool logx = false;
  bool logy = false;
  std::vector<Series> series;
};

[[nodiscard]] bool gnuplot_available();

// A string as a gnuplot string literal.
[[nodiscard]] std::string gnuplot_quote(const std::string& s);

// Runs `gnuplot script` inside dir. Returns false with a reason if gnuplot is missing or fails
// (its messages then stay in dir/gnuplot.log).
bool run_gnuplot(const std::filesystem::path& dir, const std::string& script, std::string& why);

// Writes dir/figures.gp and runs gnuplot on it, producing dir/<name>.png and .svg for each
// figure. Returns false with a reason (gnuplot missing or failing); the data stay either way.
bool draw_figures(const std::filesystem::path& dir, const std::vector<Figure>& figures, std::string& why);

// column("name") scaled: e.g. col("x_m", 1e3) -> (column("x_m")*1000)
[[nodiscard]] std::string col(const std::string& name, double scale = 1.0);

}  // namespace cats::cli
