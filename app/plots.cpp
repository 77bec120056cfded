#include "plots.hpp"

#include <cstdlib>
#include <fstream>

#include <fmt/format.h>

#include "cats/io/results.hpp"

namespace cats::cli {

bool gnuplot_available() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

std::string col(const std::string& name, double scale) {
  if (scale == 1.0) return fmt::format("(column(\"{}\"))", name);
  return fmt::format("(column(\"{}\")*{})", name, scale);
}

std::string gnuplot_quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

bool run_gnuplot(const std::filesystem::path& dir, const std::string& script, std::string& why) {
  if (!gnuplot_available()) {
    why = "gnuplot is not installed (apt-get install gnuplot-nox); the data and the script are written";
    return false;
  }
  const std::string cmd =
      fmt::format("cd {} && gnuplot {} 2> gnuplot.log", gnuplot_quote(dir.string()), gnuplot_quote(script));
  if (std::system(cmd.c_str()) != 0) {
    why = fmt::format("gnuplot failed, see {}", (dir / "gnuplot.log").string());
    return false;
  }
  std::filesystem::remove(dir / "gnuplot.log");
  return true;
}

namespace {



std::string plot_commands(const Figure& f, const std::filesystem::path& dir) {
  std::string s;
  s += fmt::format("set title {}\nset xlabel {}\nset ylabel {}\n", gnuplot_quote(f.title), gnuplot_quote(f.xlabel), gnuplot_quote(f.ylabel));
  s += f.logx ? "set logscale x\n" : "unset logscale x\n";
  s += f.logy ? "set logscale y\n" : "unset logscale y\n";
  if (!f.y2label.empty()) {
    s += fmt::format("set y2label {}\nset y2tics\nset ytics nomirror\n", gnuplot_quote(f.y2label));
  } else {
    s += "unset y2label\nunset y2tics\nset ytics mirror\n";
  }
  s += "plot ";
  for (std::size_t i = 0; i < f.series.size(); ++i) {
    const Series& se = f.series[i];
    const std::string file = std::filesystem::relative(se.csv, dir).string();
    s += fmt::format("{}{} using {}:{} with {} title {}{}", i ? ", \\\n     " : "", gnuplot_quote(file), se.x, se.y,
                     se.style, gnuplot_quote(se.title), se.right_axis ? " axes x1y2" : "");
  }
  return s + "\n";
}

}  // namespace

bool draw_figures(const std::filesystem::path& dir, const std::vector<Figure>& figures, std::string& why) {
  std::filesystem::create_directories(dir);
  std::string script =
      "# Written by cats; rerun with: gnuplot figures.gp\n"
      "set datafile separator ','\nset datafile columnheaders\nset grid\nset key top right\n";
  for (const Figure& f : figures) {
    const std::string body = plot_commands(f, dir);
    script += fmt::format("\nset terminal pngcairo size 900,560 noenhanced font 'Sans,10'\nset output {}\n{}",
                          gnuplot_quote(f.name + ".png"), body);
    script += fmt::format("set terminal svg size 900,560 noenhanced font 'Sans,10'\nset output {}\n{}\nunset output\n",
                          gnuplot_quote(f.name + ".svg"), body);
  }
  write_file_atomic(dir / "figures.gp", script);
  return run_gnuplot(dir, "figures.gp", why);
}

}  // namespace cats::cli
