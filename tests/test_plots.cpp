// The figure code's pure parts (app/plots.cpp): decimation keeps every pixel column's extremes and
// bounds the output; a controller has one colour in every figure; display units; gnuplot quoting.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <set>
#include <sstream>

#include "support.hpp"

#include <gtest/gtest.h>

#include "cats/scenario/scenario.hpp"
#include "plots.hpp"

namespace cats::cli {
namespace {

Series noisy_series(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  Series s;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = 60.0 * static_cast<double>(i) / static_cast<double>(n - 1);
    s.x.push_back(t);
    s.y.push_back(std::sin(3.0 * t) + 0.1 * noise(rng) + (i == n / 3 ? 50.0 : 0.0) - (i == n / 2 ? 70.0 : 0.0));
  }
  return s;
}

// The property: for each of `columns` equal x buckets, the smallest and the largest y of the
// input are in the output (same x, same y), and the output has at most 4 points per bucket.
void expect_extremes_kept(const Series& in, const Series& out, std::size_t columns) {
  const double x0 = in.x.front(), x1 = in.x.back();
  const double per = static_cast<double>(columns) / (x1 - x0);
  auto bucket = [&](double x) { return static_cast<std::size_t>((x - x0) * per); };
  std::vector<std::size_t> lo(columns + 1, in.x.size()), hi(columns + 1, in.x.size());
  for (std::size_t i = 0; i < in.x.size(); ++i) {
    const std::size_t b = bucket(in.x[i]);
    if (lo[b] == in.x.size() || in.y[i] < in.y[lo[b]]) lo[b] = i;
    if (hi[b] == in.x.size() || in.y[i] > in.y[hi[b]]) hi[b] = i;
  }
  std::set<std::pair<double, double>> kept;
  for (std::size_t i = 0; i < out.x.size(); ++i) kept.emplace(out.x[i], out.y[i]);
  for (std::size_t b = 0; b <= columns; ++b) {
    if (lo[b] == in.x.size()) continue;
    EXPECT_TRUE(kept.count({in.x[lo[b]], in.y[lo[b]]})) << "min of column " << b << " lost";
    EXPECT_TRUE(kept.count({in.x[hi[b]], in.y[hi[b]]})) << "max of column " << b << " lost";
  }
  EXPECT_LE(out.x.size(), 4 * (columns + 1));
  EXPECT_TRUE(std::is_sorted(out.x.begin(), out.x.end()));
}

TEST(Decimation, KeepsTheMinAndMaxOfEveryPixelColumnAndBoundsTheSize) {
  for (const std::size_t columns : {1u, 7u, 620u}) {
    for (const std::size_t n : {6001u, 100001u}) {
      const Series in = noisy_series(n, static_cast<unsigned>(n + columns));
      const Series out = decimate(in, columns);
      expect_extremes_kept(in, out, columns);
      // The spikes survive, whatever the thinning.
      EXPECT_EQ(*std::max_element(out.y.begin(), out.y.end()), *std::max_element(in.y.begin(), in.y.end()));
      EXPECT_EQ(*std::min_element(out.y.begin(), out.y.end()), *std::min_element(in.y.begin(), in.y.end()));
      EXPECT_EQ(out.x.front(), in.x.front());
      EXPECT_EQ(out.x.back(), in.x.back());
    }
  }
}

TEST(Decimation, ASmallSeriesIsUnchangedAndANonFiniteValueBreaksTheLine) {
  const Series small = noisy_series(100, 1);
  const Series same = decimate(small, 620);
  EXPECT_EQ(same.x, small.x);
  EXPECT_EQ(same.y, small.y);

  Series gap = noisy_series(20001, 2);
  for (std::size_t i = 5000; i < 5100; ++i) gap.y[i] = std::numeric_limits<double>::quiet_NaN();
  const Series out = decimate(gap, 100);
  const auto nans = std::count_if(out.y.begin(), out.y.end(), [](double y) { return std::isnan(y); });
  EXPECT_EQ(nans, 1);  // one break for the whole gap
  EXPECT_LE(out.x.size(), 4u * 101u + 4u);
}

// A 1.28e9 Pa spike (12 800 bar) on a 0-250 bar signal: the axis stays within [Pt, Ps] plus the
// margin, the spike is a marker whose legend says how far off it goes, and the data file holds
// what the pixels can show, not every sample.
TEST(Figures, AClippedAxisMarksOffScalePointsAndTheDataAreThinned) {
  test::TempDir dir;
  Series p;
  p.title = "y3";
  for (int i = 0; i <= 100000; ++i) {
    p.x.push_back(i * 1e-4);
    p.y.push_back(120.0 + 50.0 * std::sin(i * 1e-3) + (i == 40000 ? 12800.0 : 0.0));
  }
  Panel panel;
  panel.ylabel = "pressure";
  panel.yunit = "bar";
  panel.ylimits = std::array{-12.5, 262.5};
  panel.series = {p};
  Figure f;
  f.name = "clip";
  f.title = "t";
  f.xlabel = "t (s)";
  f.panels = {panel};
  (void)draw_figures(dir.path(), {f});
  const std::string gp = test::read_text(dir / "clip.gp");
  const auto at = gp.find("set yrange [");
  ASSERT_NE(at, std::string::npos) << gp;
  double lo = 0.0, hi = 0.0;
  ASSERT_EQ(std::sscanf(gp.c_str() + at, "set yrange [%lf:%lf]", &lo, &hi), 2) << gp.substr(at, 60);
  EXPECT_GE(lo, -12.5);
  EXPECT_LE(hi, 262.5);
  EXPECT_LT(hi - lo, 300.0);
  EXPECT_NE(gp.find("y3: max 12957 bar"), std::string::npos) << gp;
  std::istringstream dat(test::read_text(dir / "clip.dat"));
  std::size_t lines = 0;
  for (std::string line; std::getline(dat, line);) ++lines;
  EXPECT_LT(lines, 4u * 1000u);  // 960 px wide: at most 4 points per column, far below 100 001
}

TEST(Palette, AControllerHasTheSameColourInEveryFigureAndControllersDiffer) {
  const auto names = controller_names();
  ASSERT_GE(names.size(), 2u);
  std::set<std::string> colours;
  for (const auto& n : names) {
    const std::string c = controller_colour(n);
    EXPECT_EQ(c, controller_colour(std::string(n))) << n;  // a function of the name only
    EXPECT_NE(c, "#000000") << "black is for true values";
    colours.insert(c);
  }
  EXPECT_EQ(colours.size(), names.size());
  // The palette does not repeat within kPaletteSize colours.
  std::set<std::string> palette;
  for (std::size_t i = 0; i < kPaletteSize; ++i) palette.insert(palette_colour(i));
  EXPECT_EQ(palette.size(), kPaletteSize);
}

TEST(DisplayUnits, MetricsAndColumnsShareOneTable) {
  EXPECT_EQ(display_unit("max_abs_error_after_0p3s_m").name, "mm");
  EXPECT_EQ(display_unit("max_abs_error_after_0p3s_m").scale, 1e3);
  EXPECT_EQ(display_unit("x_m").name, "mm");
  EXPECT_EQ(display_unit("max_abs_z3_pa").name, "bar");
  EXPECT_EQ(display_unit("max_abs_v_tilde_mps").name, "mm/s");
  EXPECT_EQ(display_unit("max_abs_u_v").name, "V");
  EXPECT_EQ(display_unit("max_abs_s_mps").name, "m/s");
  EXPECT_EQ(display_unit("b_hat_n_m_s").name, "N·m·s");
  const DisplayUnit torque = engineering_unit("N·m", 2.3e6);
  EXPECT_EQ(torque.name, "MN·m");
  EXPECT_DOUBLE_EQ(2.3e6 * torque.scale, 2.3);
  EXPECT_EQ(engineering_unit("m", 4.9e-6).name, "µm");
  EXPECT_EQ(engineering_unit("N", 0.0).name, "N");
}

TEST(GnuplotQuote, NothingInsideIsExpandedOrEndsTheLiteral) {
  EXPECT_EQ(gnuplot_quote("a`touch PWNED`$(x)@M"), "'a`touch PWNED`$(x)@M'");
  EXPECT_EQ(gnuplot_quote("it's"), "'it''s'");
  EXPECT_EQ(gnuplot_quote("a\nb"), "'a b'");
}

}  // namespace
}  // namespace cats::cli
