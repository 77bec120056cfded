#pragma once
// Result files: trajectory.csv and metrics.json. Files are written to a temporary name and
// renamed into place, so a reader never sees half a file.
#include <filesystem>
#include <string>

#include "cats/run.hpp"

namespace cats {

void write_trajectory_csv(const std::filesystem::path& file, const Trajectory& trajectory);

// metrics.json: scenario, controller, complete/error, every metric, wall time and step count.
[[nodiscard]] std::string metrics_json(const Scenario& scenario, const RunOutput& run);

// Writes dir/trajectory.csv and dir/metrics.json, creating dir.
void write_run(const std::filesystem::path& dir, const Scenario& scenario, const RunOutput& run);

// Writes text to file atomically (temporary file, then rename).
void write_file_atomic(const std::filesystem::path& file, const std::string& text);

}  // namespace cats
