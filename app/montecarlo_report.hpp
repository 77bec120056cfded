#pragma once
// cats sweep --sample: summary.md (pass rate with its Wilson interval, quantiles of every metric,
// the command that reruns the worst run) and the ECDF figure of one metric (docs/montecarlo.md).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "cats/sweep.hpp"
#include "plots.hpp"

namespace cats::cli {

// A word as one POSIX shell word: itself when it holds only [A-Za-z0-9_./=:+,@%-], else
// single-quoted ('\'' for a quote). For a command line printed for a person to paste.
[[nodiscard]] std::string shell_word(const std::string& word);

// `cats run SCENARIO --controller C --set KEY=V … --set scenario.seed=N --perturb KEY=V …`: the
// row alone, each drawn value round-trip exact. A drawn key of a controller's own section is a
// --set; any other a --perturb, which the controllers' parameters do not see, as in the sweep.
[[nodiscard]] std::string rerun_command(const SweepSpec& spec, const SweepRow& row);

// Writes dir/summary.md (also printed) and, unless no_figures, the figure ecdf (png, svg, gp, dat):
// the empirical CDF of `metric` per controller (× the grid's values), with `threshold` (SI) as a
// dashed vertical line. Returns the figure's status.
[[nodiscard]] FigureReport write_montecarlo_report(const std::filesystem::path& dir, const SweepSpec& spec,
                                                   const std::vector<SweepRow>& rows, const std::string& metric,
                                                   std::optional<double> threshold, bool no_figures);

}  // namespace cats::cli
