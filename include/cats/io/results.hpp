#pragma once
// Result files: trajectory.csv (or .mat, .h5) and metrics.json. Commands write them into an OutputTransaction's
// folder (cats/io/output.hpp), which is swapped in as a whole; every write is checked.
#include <filesystem>
#include <string>
#include <string_view>

#include "cats/io/csv_writer.hpp"
#include "cats/io/output.hpp"
#include "cats/io/trajectory_file.hpp"
#include "cats/run.hpp"

namespace cats {

// Header, then one row per output instant; when incomplete is not empty, a last line
// "# incomplete: <incomplete>". Throws OutputError.
void write_trajectory_csv(const std::filesystem::path& file, const Trajectory& trajectory,
                          std::string_view incomplete = {});

// metrics.json: scenario, controller, complete/interrupted/error, every metric, wall time and
// step count.
[[nodiscard]] std::string metrics_json(const Scenario& scenario, const RunOutput& run);

// Writes dir/trajectory.csv and dir/metrics.json of a run that kept its trajectory, creating dir.
// Throws OutputError.
void write_run(const std::filesystem::path& dir, const Scenario& scenario, const RunOutput& run);

// Runs the scenario with its rows streamed into dir/trajectory.<format> (trajectory_file.hpp) as
// they are computed, then writes dir/metrics.json (and the metrics into a MAT or HDF5 file too);
// creates dir. Memory does not grow with the duration unless options.keep_trajectory. Throws
// OutputError (after the run, for a write that failed during it).
[[nodiscard]] RunOutput run_into(const std::filesystem::path& dir, const Scenario& scenario,
                                 const std::string& controller, RunOptions options,
                                 OutputFormat format = OutputFormat::csv);

// Writes text to file through a uniquely named temporary file and a rename, every step checked
// and fsynced; throws OutputError. Inside an OutputTransaction's folder write_file is enough.
void write_file_atomic(const std::filesystem::path& file, const std::string& text);

}  // namespace cats
