#pragma once
// Figures drawn by gnuplot, and the display units figures and tables share.
//
// Every figure gets its own data file (<name>.dat, thinned to what the figure's pixels can show),
// its own script (<name>.gp, which a user can restyle and rerun) and its own gnuplot process; up
// to one process per core runs at a time. gnuplot is started with an argument vector, never
// through a shell, and every string in a script is a single-quoted gnuplot literal, in which
// gnuplot expands neither backquotes nor @macros.
#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace cats::cli {

// How a quantity is shown: display value = SI value × scale, in unit `name`.
struct DisplayUnit {
  std::string name;
  double scale = 1.0;
};

// The display unit of a trajectory column or of a metric over one (max_abs_<column>[_after_0p3s],
// rms_<column>...): lengths in mm, velocities in mm/s, pressures in bar, voltages in V; other
// quantities in their SI unit. The one table for compare's table, sweep summaries and figures.
[[nodiscard]] DisplayUnit display_unit(std::string_view quantity);

// An SI unit with the engineering prefix that puts max_abs in [1, 1000): ("N·m", 2.3e6) →
// {"MN·m", 1e-6}. Axis labels carry the prefix; tick labels stay plain numbers.
[[nodiscard]] DisplayUnit engineering_unit(std::string_view si_unit, double max_abs);

// A string as a single-quoted gnuplot literal ('' for a quote; control characters become spaces).
[[nodiscard]] std::string gnuplot_quote(std::string_view s);

// The colour of a controller in every figure: fixed by its place in the controller registry.
[[nodiscard]] std::string controller_colour(std::string_view controller);
// Colour i of the fixed palette (colour-blind safe, black excluded: it is kept for true values).
[[nodiscard]] std::string palette_colour(std::size_t i);
inline constexpr std::size_t kPaletteSize = 7;

struct Series {
  std::vector<double> x, y;  // display units; a non-finite y breaks the line
  std::string title;
  std::string colour = "#000000";
  std::string style = "lines lw 1.5";  // gnuplot's "with" clause without the colour
};

// The series thinned to what `columns` pixel columns can show: of the points in each column (x
// range split evenly), the first, the smallest, the largest and the last, in x order (the M4 rule:
// a line through them covers the pixels a line through every point covers, so peaks survive). A
// non-finite x or y becomes one NaN that breaks the line. At most 4 points per column plus the
// breaks; a series of at most 4 × columns points is returned as it is.
[[nodiscard]] Series decimate(const Series& s, std::size_t columns);

struct Panel {
  std::string ylabel;  // the quantity; the axis reads "ylabel (yunit)"
  std::string yunit;
  std::vector<Series> series;
  // The y axis autoscales to the data but never beyond these limits; points beyond them are
  // drawn as triangles at the border, with a legend entry giving how far off they go.
  std::optional<std::array<double, 2>> ylimits;
  std::optional<std::array<double, 2>> yrange;  // a fixed range (no off-scale marks)
  bool logy = false;
};

struct Figure {
  std::string name;  // file stem: name.png, name.svg, name.gp, name.dat
  std::string title;
  std::string xlabel;
  std::vector<Panel> panels;  // stacked top to bottom on a shared x axis
  bool logx = false;
  std::vector<std::pair<std::string, double>> xtics;  // named ticks (non-numeric sweep values)
  int width_px = 960;
};

enum class FigureStatus { drawn, no_gnuplot, failed };

struct FigureReport {
  FigureStatus status = FigureStatus::drawn;
  std::string message;  // for people: which figure failed and where gnuplot's messages are
};

// The gnuplot executable found on PATH (absolute), or nothing.
[[nodiscard]] std::optional<std::filesystem::path> find_gnuplot();

// Writes every figure's data and script into dir (and figures.gp, which loads them all), runs
// gnuplot on them in parallel and checks each: exit status 0 and name.png, name.svg non-empty.
// A failed figure keeps its gnuplot messages in dir/name.log. Throws only if a file cannot be
// written.
[[nodiscard]] FigureReport draw_figures(const std::filesystem::path& dir, const std::vector<Figure>& figures);

}  // namespace cats::cli
