#pragma once
// The trajectory file of a run, in the format `--format` chooses (docs/formats.md):
//   csv  trajectory.csv  CsvTrajectoryWriter (cats/io/csv_writer.hpp)
//   mat  trajectory.mat  MatTrajectoryWriter (cats/io/mat_writer.hpp), MATLAB v5, for MATLAB,
//                        Octave and scipy.io.loadmat
//   h5   trajectory.h5   H5TrajectoryWriter (cats/io/h5_writer.hpp), HDF5, for h5py and MATLAB
// Each is a RowSink streamed while the run goes; none holds the whole run in memory.
#include <filesystem>
#include <memory>
#include <string>

#include "cats/params.hpp"
#include "cats/sim/metrics.hpp"
#include "cats/sim/sink.hpp"

namespace cats {

enum class OutputFormat { csv, mat, h5 };

// "csv", "mat", "h5": the names --format takes, which are also the files' extensions.
[[nodiscard]] const NameTable<OutputFormat>& output_format_names();

// "<stem>.csv", "<stem>.mat" or "<stem>.h5".
[[nodiscard]] std::string output_file_name(std::string_view stem, OutputFormat format);

// A trajectory file: a RowSink whose end() leaves a complete, closed file (marked incomplete for
// a run that did not finish), to which add_metrics() then adds the run's metrics.
class TrajectoryFile : public RowSink {
 public:
  // After end(): the run's metrics, kept in the file where the format has room for them (MAT: a
  // struct `metrics`, HDF5: the group /metrics; CSV: none, they are in metrics.json). Throws
  // OutputError.
  virtual void add_metrics(const Metrics& metrics) = 0;
};

// Creates file (truncated) in the format; throws OutputError.
[[nodiscard]] std::unique_ptr<TrajectoryFile> open_trajectory_file(OutputFormat format,
                                                                   const std::filesystem::path& file);

}  // namespace cats
