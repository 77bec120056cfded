#include "plots.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <thread>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cats/io/results.hpp"
#include "cats/scenario/scenario.hpp"

extern char** environ;

namespace cats::cli {
namespace {

// Quantity (trajectory column or signal name) → display unit. Exact names first, then the unit
// suffix the name carries (docs/scenario.md: every key and column carries its SI unit).
struct UnitRule {
  std::string_view match;
  bool exact;
  std::string_view unit;
  double scale;
};
constexpr std::array kUnitRules = {
    UnitRule{"s_mps", true, "m/s", 1.0},     // dobapc's sliding surface, eq. (14); the paper quotes m/s
    UnitRule{"_n_m_s", false, "N·m·s", 1.0},  // B̂
    UnitRule{"_m_s", false, "m·s", 1.0},      // PID's integral of the error
    UnitRule{"_mps", false, "mm/s", 1e3},
    UnitRule{"_m", false, "mm", 1e3},
    UnitRule{"_pa", false, "bar", 1e-5},
    UnitRule{"_v", false, "V", 1.0},
    UnitRule{"_nm", false, "N·m", 1.0},
    UnitRule{"_n", false, "N", 1.0},
    UnitRule{"_s", false, "s", 1.0},
};

}  // namespace

DisplayUnit display_unit(std::string_view q) {
  for (std::string_view prefix : {"max_abs_", "rms_"}) {
    if (q.starts_with(prefix)) {
      q.remove_prefix(prefix.size());
      break;
    }
  }
  if (q.ends_with("_after_0p3s")) q.remove_suffix(std::string_view("_after_0p3s").size());
  for (const UnitRule& r : kUnitRules) {
    if (r.exact ? q == r.match : q.ends_with(r.match)) return {std::string(r.unit), r.scale};
  }
  return {"", 1.0};
}

DisplayUnit engineering_unit(std::string_view si_unit, double max_abs) {
  static constexpr std::array<std::string_view, 9> prefixes = {"p", "n", "µ", "m", "", "k", "M", "G", "T"};
  if (!(max_abs > 0.0) || !std::isfinite(max_abs)) return {std::string(si_unit), 1.0};
  const int k = std::clamp(static_cast<int>(std::floor(std::log10(max_abs) / 3.0)), -4, 4);
  return {fmt::format("{}{}", prefixes[static_cast<std::size_t>(k + 4)], si_unit), std::pow(10.0, -3.0 * k)};
}

std::string gnuplot_quote(std::string_view s) {
  // Inside '…' gnuplot knows no escapes and expands neither `…` nor @macros (checked with 5.4);
  // a newline would end the command, so control characters become spaces.
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') {
      out += "''";
    } else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out + "'";
}

std::string palette_colour(std::size_t i) {
  // Okabe & Ito's colour-blind safe set, without black and yellow (too light on white).
  static constexpr std::array<std::string_view, kPaletteSize> colours = {"#0072b2", "#d55e00", "#009e73", "#cc79a7",
                                                                        "#e69f00", "#56b4e9", "#7f4f24"};
  return std::string(colours[i % kPaletteSize]);
}

std::string controller_colour(std::string_view controller) {
  const auto names = controller_names();
  const auto it = std::find(names.begin(), names.end(), controller);
  return palette_colour(it == names.end() ? names.size() : static_cast<std::size_t>(it - names.begin()));
}

std::optional<std::filesystem::path> find_gnuplot() {
  const char* path = std::getenv("PATH");
  std::string_view rest = path ? path : "/usr/local/bin:/usr/bin:/bin";
  while (!rest.empty()) {
    const auto colon = rest.find(':');
    const std::string_view entry = rest.substr(0, colon);
    rest = colon == std::string_view::npos ? std::string_view() : rest.substr(colon + 1);
    if (entry.empty()) continue;  // the current folder: never
    std::error_code ec;
    const std::filesystem::path candidate = std::filesystem::absolute(std::filesystem::path(entry) / "gnuplot", ec);
    if (!ec && std::filesystem::is_regular_file(candidate, ec) && ::access(candidate.c_str(), X_OK) == 0) {
      return candidate;
    }
  }
  return std::nullopt;
}

Series decimate(const Series& s, std::size_t columns) {
  if (s.x.size() <= 4 * columns || columns == 0) return s;
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0;
  for (double x : s.x) {
    if (std::isfinite(x)) {
      x0 = std::min(x0, x);
      x1 = std::max(x1, x);
    }
  }
  if (!(x1 > x0)) return s;
  Series out = s;
  out.x.clear();
  out.y.clear();
  const double per = static_cast<double>(columns) / (x1 - x0);
  std::size_t i = 0;
  const std::size_t n = s.x.size();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  while (i < n) {
    if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
      if (out.y.empty() || !std::isnan(out.y.back())) {
        out.x.push_back(s.x[i]);
        out.y.push_back(nan);
      }
      ++i;
      continue;
    }
    const auto column = static_cast<std::size_t>((s.x[i] - x0) * per);
    std::size_t first = i, lo = i, hi = i, last = i;
    for (++i; i < n && std::isfinite(s.x[i]) && std::isfinite(s.y[i]) &&
              static_cast<std::size_t>((s.x[i] - x0) * per) == column;
         ++i) {
      if (s.y[i] < s.y[lo]) lo = i;
      if (s.y[i] > s.y[hi]) hi = i;
      last = i;
    }
    std::array<std::size_t, 4> keep = {first, lo, hi, last};
    std::sort(keep.begin(), keep.end());
    for (std::size_t k = 0; k < keep.size(); ++k) {
      if (k > 0 && keep[k] == keep[k - 1]) continue;
      out.x.push_back(s.x[keep[k]]);
      out.y.push_back(s.y[keep[k]]);
    }
  }
  return out;
}

namespace {

constexpr double kLeft = 0.105;  // plot area's left edge, fraction of the width

// The plot area's right edge: the key (legend) sits to its right, as wide as its longest entry
// (about 8 px a character at 11 pt, plus the line sample), between 20 % and 50 % of the width.
double right_edge(const Figure& f) {
  std::size_t longest = 0;
  for (const Panel& p : f.panels) {
    for (const Series& s : p.series) {
      longest = std::max(longest, s.title.size());
      // An off-scale mark's entry: "<title>: max <value> <unit>" (panel_plot).
      const bool off_scale = p.ylimits && std::any_of(s.y.begin(), s.y.end(), [&p](double y) {
                               return std::isfinite(y) && (y < (*p.ylimits)[0] || y > (*p.ylimits)[1]);
                             });
      if (off_scale) longest = std::max(longest, s.title.size() + 18 + p.yunit.size());
    }
  }
  const double key_px = 75.0 + 8.0 * static_cast<double>(longest);
  return std::clamp(1.0 - key_px / f.width_px, 0.5, 0.8);
}
constexpr int kPanelHeightPx = 320, kTitlePx = 36, kBottomPx = 66;

int height_px(const Figure& f) {
  return kTitlePx + kBottomPx + static_cast<int>(f.panels.size()) * kPanelHeightPx;
}

std::size_t plot_columns(const Figure& f) { return static_cast<std::size_t>(f.width_px * (right_edge(f) - kLeft)); }

void append_block(std::string& dat, const std::vector<double>& x, const std::vector<double>& y) {
  bool any = false;
  for (std::size_t i = 0; i < x.size() && i < y.size(); ++i) {
    if (!std::isfinite(y[i]) || !std::isfinite(x[i])) {
      dat += '\n';  // one blank line: gnuplot breaks the line here
      continue;
    }
    fmt::format_to(std::back_inserter(dat), "{:.9g} {:.9g}\n", x[i], y[i]);
    any = true;
  }
  if (!any) dat += "nan nan\n";  // an empty block would shift every later index
  dat += "\n\n";
}

std::string fmt_range(double lo, double hi) { return fmt::format("[{:.9g}:{:.9g}]", lo, hi); }

struct PanelData {
  std::string plot;  // the plot command
  std::string range;  // set yrange …
};

// Writes the panel's blocks into dat (from index `index` on) and returns its plot command.
PanelData panel_plot(const Figure& f, const Panel& p, std::string& dat, std::size_t& index) {
  std::vector<std::string> parts;
  PanelData out;
  out.range = "set yrange [*:*]\n";
  std::optional<std::array<double, 2>> range = p.yrange;
  if (p.ylimits) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const Series& s : p.series) {
      for (double y : s.y) {
        if (!std::isfinite(y)) continue;
        lo = std::min(lo, std::max(y, (*p.ylimits)[0]));
        hi = std::max(hi, std::min(y, (*p.ylimits)[1]));
      }
    }
    if (!(hi > lo)) {
      const double c = std::isfinite(lo) ? lo : 0.5 * ((*p.ylimits)[0] + (*p.ylimits)[1]);
      const double half = std::max(std::abs(c) * 0.05, 1e-9);
      lo = c - half;
      hi = c + half;
    }
    const double pad = 0.04 * (hi - lo);
    range = {std::max(lo - pad, (*p.ylimits)[0]), std::min(hi + pad, (*p.ylimits)[1])};
  }
  if (range) out.range = fmt::format("set yrange {}\n", fmt_range((*range)[0], (*range)[1]));
  const std::size_t columns = plot_columns(f);
  for (const Series& s : p.series) {
    const Series thin = decimate(s, columns);
    append_block(dat, thin.x, thin.y);
    parts.push_back(fmt::format("'{}.dat' index {} using 1:2 with {} lc rgb {} title {}", f.name, index++, s.style,
                                gnuplot_quote(s.colour), gnuplot_quote(s.title)));
  }
  if (p.ylimits) {
    // Off-scale samples: a triangle at the border, one per few pixel columns; the legend entry
    // gives how far off they go.
    for (const Series& s : p.series) {
      for (int side = 0; side < 2; ++side) {
        const double border = (*range)[side];
        std::vector<double> mx, my;
        bool any = false;
        double worst = border;
        double last_x = -std::numeric_limits<double>::infinity();
        double x_min = s.x.empty() ? 0.0 : s.x.front(), x_max = s.x.empty() ? 1.0 : s.x.back();
        const double spacing = (x_max - x_min) / static_cast<double>(std::max<std::size_t>(columns / 4, 1));
        for (std::size_t i = 0; i < s.y.size(); ++i) {
          const double y = s.y[i];
          if (!std::isfinite(y) || (side == 0 ? y >= border : y <= border)) continue;
          any = true;
          worst = side == 0 ? std::min(worst, y) : std::max(worst, y);
          if (s.x[i] - last_x >= spacing) {
            mx.push_back(s.x[i]);
            my.push_back(border);
            last_x = s.x[i];
          }
        }
        if (!any) continue;
        append_block(dat, mx, my);
        parts.push_back(fmt::format(
            "'{}.dat' index {} using 1:2 with points pt {} ps 1.2 lc rgb {} title {}", f.name, index++,
            side == 0 ? 11 : 9, gnuplot_quote(s.colour),
            gnuplot_quote(fmt::format("{}: {} {:.5g} {}", s.title, side == 0 ? "min" : "max", worst, p.yunit))));
      }
    }
  }
  out.plot = "plot " + fmt::format("{}", fmt::join(parts, ", \\\n     ")) + "\n";
  return out;
}

// The script of one figure: the same multiplot drawn as PNG and as SVG.
std::string figure_script(const Figure& f, std::string& dat) {
  const int h = height_px(f);
  const double right = right_edge(f);
  // The x range of every point, whether or not its y is finite: a panel whose values are all NaN
  // (a metric no run reached) still has axes, and gnuplot does not refuse to plot it.
  std::string x_range = "set autoscale x\n";
  {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const Panel& p : f.panels) {
      for (const Series& s : p.series) {
        for (double x : s.x) {
          if (std::isfinite(x) && (!f.logx || x > 0.0)) {
            lo = std::min(lo, x);
            hi = std::max(hi, x);
          }
        }
      }
    }
    if (hi > lo) {
      x_range = fmt::format("set xrange {}\n", fmt_range(lo, hi));
    } else if (hi == lo) {
      const double half = lo == 0.0 ? 1.0 : std::abs(lo) * 0.5;
      x_range = fmt::format("set xrange {}\n", fmt_range(f.logx ? lo / 2.0 : lo - half, f.logx ? lo * 2.0 : lo + half));
    }
  }
  std::string body = fmt::format("set multiplot title {}\n", gnuplot_quote(f.title));
  std::size_t index = 0;
  const double top = 1.0 - static_cast<double>(kTitlePx) / h;
  const double step = static_cast<double>(kPanelHeightPx) / h;
  for (std::size_t k = 0; k < f.panels.size(); ++k) {
    const Panel& p = f.panels[k];
    const bool bottom = k + 1 == f.panels.size();
    const double t = top - static_cast<double>(k) * step;
    const double b = t - step + (bottom ? 0.0 : 0.012);
    body += fmt::format("set lmargin at screen {:.4f}\nset rmargin at screen {:.4f}\n", kLeft, right);
    body += fmt::format("set tmargin at screen {:.4f}\nset bmargin at screen {:.4f}\n", t - 0.012, b);
    body += fmt::format("set key at screen {:.4f}, {:.4f} left top Left reverse samplen 2.5 spacing 1.15\n",
                        right + 0.015, t - 0.02);
    body += fmt::format("set ylabel {}\n", gnuplot_quote(p.yunit.empty() ? p.ylabel : p.ylabel + " (" + p.yunit + ")"));
    body += p.logy ? "set logscale y\nset format y '%g'\n" : "unset logscale y\nset format y '%g'\n";
    body += f.logx ? "set logscale x\n" : "unset logscale x\n";
    if (!f.xtics.empty()) {
      std::vector<std::string> tics;
      for (const auto& [label, x] : f.xtics) tics.push_back(fmt::format("{} {:.9g}", gnuplot_quote(label), x));
      body += fmt::format("set xtics ({})\n", fmt::join(tics, ", "));
    }
    body += bottom ? fmt::format("set format x '%g'\nset xlabel {}\n", gnuplot_quote(f.xlabel))
                   : "set format x ''\nunset xlabel\n";
    const PanelData pd = panel_plot(f, p, dat, index);
    body += x_range + pd.range + pd.plot;
  }
  body += "unset multiplot\n";
  std::string s = fmt::format("# Written by cats. Rerun in this folder with: gnuplot {}.gp\n", f.name);
  s += "set grid\nset border lw 1\nset tics out nomirror\nset autoscale xfix\nset datafile missing 'nan'\n";
  s += fmt::format("set terminal pngcairo size {},{} noenhanced font 'Sans,11'\nset output {}\n{}", f.width_px, h,
                   gnuplot_quote(f.name + ".png"), body);
  s += fmt::format("set terminal svg size {},{} noenhanced font 'Sans,11'\nset output {}\n{}unset output\n",
                   f.width_px, h, gnuplot_quote(f.name + ".svg"), body);
  return s;
}

// gnuplot -d NAME.gp inside dir, stdin from /dev/null, stdout and stderr to NAME.log. No shell.
pid_t spawn_gnuplot(const std::filesystem::path& gnuplot, const std::filesystem::path& dir, const std::string& name,
                    std::string& why) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  const std::string log = name + ".log";
  const std::string script = name + ".gp";
  posix_spawn_file_actions_addchdir_np(&actions, dir.c_str());
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDERR_FILENO, STDOUT_FILENO);
  std::string arg0 = gnuplot.string(), arg1 = "-d", arg2 = script;
  std::array<char*, 4> argv = {arg0.data(), arg1.data(), arg2.data(), nullptr};
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, arg0.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    why = fmt::format("cannot start {}: {}", arg0, std::strerror(rc));
    return -1;
  }
  return pid;
}

}  // namespace

namespace {

// ": <the last lines of log>" (gnuplot's messages, for an error message: the temporary folder
// they are in is removed when the command fails), or "" when log is empty or absent.
std::string gnuplot_messages(const std::filesystem::path& log) {
  std::ifstream in(log);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) lines.push_back(line);
  }
  if (lines.size() > 5) lines.erase(lines.begin(), lines.end() - 5);
  return lines.empty() ? std::string() : fmt::format(": {}", fmt::join(lines, " | "));
}

}  // namespace

FigureReport draw_figures(const std::filesystem::path& dir, const std::vector<Figure>& figures) {
  std::filesystem::create_directories(dir);
  std::string index = "# Written by cats. Redraw every figure in this folder with: gnuplot figures.gp\n";
  for (const Figure& f : figures) {
    std::string dat;
    const std::string script = figure_script(f, dat);
    write_file_atomic(dir / (f.name + ".dat"), dat);
    write_file_atomic(dir / (f.name + ".gp"), script);
    index += fmt::format("reset\nload {}\n", gnuplot_quote(f.name + ".gp"));
    for (const char* ext : {".png", ".svg", ".log"}) std::filesystem::remove(dir / (f.name + ext));
  }
  if (figures.size() > 1) write_file_atomic(dir / "figures.gp", index);

  const auto gnuplot = find_gnuplot();
  if (!gnuplot) {
    return {FigureStatus::no_gnuplot,
            "gnuplot is not on PATH (apt-get install gnuplot-nox); the data and the scripts are written"};
  }
  const std::size_t parallel = std::clamp<std::size_t>(std::thread::hardware_concurrency(), 1, figures.size());
  std::vector<std::string> failures;
  std::vector<std::pair<pid_t, std::size_t>> running;
  std::size_t next = 0;
  auto finish = [&](std::size_t i, int raw) {
    const Figure& f = figures[i];
    const std::filesystem::path log = dir / (f.name + ".log");
    if (!WIFEXITED(raw) || WEXITSTATUS(raw) != 0) {
      failures.push_back(fmt::format("{}: gnuplot {}{}", f.name,
                                     WIFEXITED(raw) ? fmt::format("exited with {}", WEXITSTATUS(raw)) : "was killed",
                                     gnuplot_messages(log)));
      return;
    }
    for (const char* ext : {".png", ".svg"}) {
      std::error_code ec;
      const auto file = dir / (f.name + ext);
      const auto size = std::filesystem::file_size(file, ec);
      if (ec || size == 0) {
        failures.push_back(fmt::format("{}{} is {}{}", f.name, ext, ec ? "missing" : "empty", gnuplot_messages(log)));
        return;
      }
    }
    std::filesystem::remove(log);
  };
  while (next < figures.size() || !running.empty()) {
    while (next < figures.size() && running.size() < parallel) {
      std::string why;
      const pid_t pid = spawn_gnuplot(*gnuplot, dir, figures[next].name, why);
      if (pid < 0) {
        failures.push_back(fmt::format("{}: {}", figures[next].name, why));
      } else {
        running.emplace_back(pid, next);
      }
      ++next;
    }
    if (running.empty()) continue;
    int raw = 0;
    const pid_t done = ::waitpid(running.front().first, &raw, 0);
    if (done < 0 && errno == EINTR) continue;
    finish(running.front().second, done < 0 ? -1 : raw);
    running.erase(running.begin());
  }
  if (!failures.empty()) {
    return {FigureStatus::failed, fmt::format("{} of {} figures failed: {}", failures.size(), figures.size(),
                                              fmt::join(failures, "; "))};
  }
  return {FigureStatus::drawn, ""};
}

}  // namespace cats::cli
