// trajectory.mat and trajectory.h5 (docs/formats.md), read back with matio and libhdf5: the
// values exactly, the units, the incomplete mark, the metrics, reruns byte-identical, failures as
// OutputError, and row() without allocation.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <hdf5.h>
#include <matio.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>

#include "cats/io/h5_writer.hpp"
#include "cats/io/mat_writer.hpp"
#include "cats/io/results.hpp"
#include "cats/registry.hpp"
#include "cats/scenario/scenario.hpp"
#include "cats/sim/columns.hpp"
#include "counting_new.hpp"
#include "support.hpp"

namespace cats {
namespace {

using ::testing::HasSubstr;

// A table of rows over several chunks and a partial last one, with values whose bits matter
// (negative zero, a subnormal, the largest double, 1/3, an infinity).
Trajectory awkward_table(std::size_t rows) {
  Trajectory t;
  t.columns = {"t_s", "x_m", "b_hat_n_m_s", "faults_active"};
  for (std::size_t r = 0; r < rows; ++r) {
    const double i = static_cast<double>(r);
    t.values.push_back(i * 1e-3);
    t.values.push_back(r % 5 == 0   ? -0.0
                       : r % 5 == 1 ? std::numeric_limits<double>::denorm_min()
                       : r % 5 == 2 ? std::numeric_limits<double>::max()
                       : r % 5 == 3 ? 1.0 / 3.0 + i
                                    : -std::numeric_limits<double>::infinity());
    t.values.push_back(std::sin(i) * 1e5);
    t.values.push_back(static_cast<double>(r & 7u));
  }
  return t;
}

constexpr std::size_t kRows = 2 * 4096 + 17;

bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

std::string mat_text(matvar_t* v) {
  if (v == nullptr || v->class_type != MAT_C_CHAR || v->data == nullptr) return "<not char>";
  return std::string(static_cast<const char*>(v->data), v->nbytes);
}

struct MatFile {
  explicit MatFile(const std::filesystem::path& file) : mat(Mat_Open(file.c_str(), MAT_ACC_RDONLY)) {}
  ~MatFile() {
    if (mat != nullptr) Mat_Close(mat);
  }
  MatFile(const MatFile&) = delete;
  MatFile& operator=(const MatFile&) = delete;
  // The variable, read whole (nullptr if absent); freed with the file object.
  matvar_t* read(const char* name) {
    matvar_t* v = Mat_VarRead(mat, name);
    if (v != nullptr) vars.emplace_back(v, Mat_VarFree);
    return v;
  }
  mat_t* mat;
  std::vector<std::unique_ptr<matvar_t, void (*)(matvar_t*)>> vars;
};

TEST(ColumnUnit, EveryColumnOfEveryControllerHasItsSiUnit) {
  // A suffix alone names nothing; metrics are in their column's unit, rates per second.
  const std::pair<const char*, const char*> kCases[] = {
      {"t_s", "s"},
      {"x_m", "m"},
      {"v_mps", "m/s"},
      {"a_hat_mps2", "m/s^2"},
      {"f_hat_mps3", "m/s^3"},
      {"p1_pa", "Pa"},
      {"u_v", "V"},
      {"load_torque_nm", "N*m"},
      {"integral_error_m_s", "m*s"},
      {"b_hat_n_m_s", "N*m*s"},
      {"faults_active", "1"},
      {"safety_tripped", "1"},
      {"my_signal", ""},
      {"_m", ""},
      {"max_abs_s_mps_after_0p3s", "m/s"},
      {"max_abs_error_after_0p3s_m", "m"},
      {"u_variation_v_per_s", "V/s"},
      {"saturated_fraction", ""},
  };
  for (const auto& [name, unit] : kCases) EXPECT_EQ(column_unit(name), unit) << name;
  const Scenario sc = load_scenario(test::paper_scenario());
  for (const std::string& c : {std::string("pid"), std::string("dobapc"), std::string("adrc")}) {
    for (const std::string& name : trajectory_columns(*make_controller(sc, c))) {
      EXPECT_NE(column_unit(name), "") << c << ": " << name;
    }
  }
}

TEST(MatWriter, ValuesRoundTripExactlyWithUnitsAndMetrics) {
  const test::TempDir dir;
  const Trajectory t = awkward_table(kRows);
  {
    MatTrajectoryWriter w(dir / "t.mat");
    replay(t, w, {});
    w.add_metrics({{"max_abs_error_m", 1.0 / 7.0}, {"rms_error_m", 2.5e-9}});
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "t.mat.columns.tmp"));
  MatFile f(dir / "t.mat");
  ASSERT_NE(f.mat, nullptr);
  EXPECT_EQ(Mat_GetVersion(f.mat), MAT_FT_MAT5);
  for (std::size_t c = 0; c < t.columns.size(); ++c) {
    matvar_t* v = f.read(t.columns[c].c_str());
    ASSERT_NE(v, nullptr) << t.columns[c];
    ASSERT_EQ(v->class_type, MAT_C_DOUBLE);
    ASSERT_EQ(v->rank, 2);
    ASSERT_EQ(v->dims[0], kRows);
    ASSERT_EQ(v->dims[1], 1u);
    const auto* values = static_cast<const double*>(v->data);
    std::size_t differ = 0;
    for (std::size_t r = 0; r < kRows; ++r) differ += same_bits(values[r], t.at(r, c)) ? 0 : 1;
    EXPECT_EQ(differ, 0u) << t.columns[c];
  }
  matvar_t* columns = f.read("columns");
  ASSERT_NE(columns, nullptr);
  ASSERT_EQ(columns->class_type, MAT_C_CELL);
  ASSERT_EQ(columns->dims[1], t.columns.size());
  for (std::size_t c = 0; c < t.columns.size(); ++c) {
    EXPECT_EQ(mat_text(Mat_VarGetCell(columns, static_cast<int>(c))), t.columns[c]);
  }
  matvar_t* units = f.read("units");
  ASSERT_NE(units, nullptr);
  ASSERT_EQ(units->class_type, MAT_C_STRUCT);
  for (const std::string& c : t.columns) {
    EXPECT_EQ(mat_text(Mat_VarGetStructFieldByName(units, c.c_str(), 0)), column_unit(c)) << c;
  }
  EXPECT_EQ(f.read("incomplete"), nullptr);  // complete
  matvar_t* metrics = f.read("metrics");
  ASSERT_NE(metrics, nullptr);
  matvar_t* m = Mat_VarGetStructFieldByName(metrics, "max_abs_error_m", 0);
  ASSERT_NE(m, nullptr);
  EXPECT_TRUE(same_bits(*static_cast<const double*>(m->data), 1.0 / 7.0));
}

TEST(MatWriter, IncompleteRunIsMarkedAndEmptyRunHasEmptyColumns) {
  const test::TempDir dir;
  const auto expect = [&dir](const char* leaf, std::size_t rows, const RunEnd& how, const std::string& mark) {
    {
      MatTrajectoryWriter w(dir / leaf);
      replay(awkward_table(rows), w, how);
    }
    MatFile f(dir / leaf);
    EXPECT_EQ(mat_text(f.read("incomplete")), mark) << leaf;
    matvar_t* x = f.read("x_m");
    ASSERT_NE(x, nullptr) << leaf;
    EXPECT_EQ(x->dims[0], rows) << leaf;
  };
  expect("t.mat", 3, {false, true, "interrupted by SIGINT\nat t = 0.002 s", 0.002},
         "interrupted by SIGINT at t = 0.002 s");
  expect("empty.mat", 0, {false, false, "", 0.0}, "stopped early");
}

// H5 helpers: a dataset's values, a string attribute.
std::vector<double> h5_column(hid_t file, const std::string& name) {
  const hid_t d = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
  if (d < 0) return {};
  const hid_t space = H5Dget_space(d);
  hsize_t n = 0;
  H5Sget_simple_extent_dims(space, &n, nullptr);
  std::vector<double> v(n);
  if (n > 0) H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(space);
  H5Dclose(d);
  return v;
}

std::string h5_string_attribute(hid_t object, const char* name) {
  if (H5Aexists(object, name) <= 0) return "<absent>";
  const hid_t a = H5Aopen(object, name, H5P_DEFAULT);
  const hid_t type = H5Aget_type(a);
  char* p = nullptr;
  std::string s = "<unreadable>";
  if (H5Tis_variable_str(type) > 0 && H5Aread(a, type, &p) >= 0 && p != nullptr) {
    s = p;
    H5free_memory(p);
  }
  H5Tclose(type);
  H5Aclose(a);
  return s;
}

TEST(H5Writer, ValuesRoundTripExactlyWithUnitsChunkedAndCompressed) {
  const test::TempDir dir;
  const Trajectory t = awkward_table(kRows);
  {
    H5TrajectoryWriter w(dir / "t.h5");
    replay(t, w, {});
    w.add_metrics({{"max_abs_error_m", 1.0 / 7.0}, {"rms_error_m", 2.5e-9}});
  }
  const hid_t file = H5Fopen((dir / "t.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  for (std::size_t c = 0; c < t.columns.size(); ++c) {
    const std::vector<double> v = h5_column(file, t.columns[c]);
    ASSERT_EQ(v.size(), kRows) << t.columns[c];
    std::size_t differ = 0;
    for (std::size_t r = 0; r < kRows; ++r) differ += same_bits(v[r], t.at(r, c)) ? 0 : 1;
    EXPECT_EQ(differ, 0u) << t.columns[c];
    const hid_t d = H5Dopen2(file, t.columns[c].c_str(), H5P_DEFAULT);
    EXPECT_EQ(h5_string_attribute(d, "unit"), column_unit(t.columns[c]));
    const hid_t dcpl = H5Dget_create_plist(d);
    hsize_t chunk = 0;
    EXPECT_EQ(H5Pget_layout(dcpl), H5D_CHUNKED);
    EXPECT_EQ(H5Pget_chunk(dcpl, 1, &chunk), 1);
    EXPECT_EQ(chunk, 4096u);
    bool deflate = false;
    for (int i = 0; i < H5Pget_nfilters(dcpl); ++i) {
      unsigned flags = 0;
      size_t nelmts = 0;
      deflate = deflate || H5Pget_filter2(dcpl, static_cast<unsigned>(i), &flags, &nelmts, nullptr, 0, nullptr,
                                          nullptr) == H5Z_FILTER_DEFLATE;
    }
    EXPECT_TRUE(deflate) << t.columns[c];
    H5Pclose(dcpl);
    H5Dclose(d);
  }
  EXPECT_EQ(h5_string_attribute(file, "incomplete"), "<absent>");
  const hid_t metrics = H5Gopen2(file, "metrics", H5P_DEFAULT);
  ASSERT_GE(metrics, 0);
  const hid_t a = H5Aopen(metrics, "max_abs_error_m", H5P_DEFAULT);
  double m = 0.0;
  EXPECT_GE(H5Aread(a, H5T_NATIVE_DOUBLE, &m), 0);
  EXPECT_TRUE(same_bits(m, 1.0 / 7.0));
  H5Aclose(a);
  H5Gclose(metrics);
  H5Fclose(file);
}

TEST(H5Writer, IncompleteRunIsMarked) {
  const test::TempDir dir;
  {
    H5TrajectoryWriter w(dir / "t.h5");
    replay(awkward_table(5000), w, {false, false, "diverged at t = 4.999 s:\nx_m not finite", 4.999});
  }
  const hid_t file = H5Fopen((dir / "t.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  EXPECT_EQ(h5_string_attribute(file, "incomplete"), "diverged at t = 4.999 s: x_m not finite");
  EXPECT_EQ(h5_column(file, "t_s").size(), 5000u);
  H5Fclose(file);
}

// The same rows give the same bytes (no dates in the header, no object times).
TEST(Formats, RerunsAreByteIdentical) {
  const test::TempDir dir;
  const Trajectory t = awkward_table(kRows);
  for (const char* leaf : {"a", "b"}) {
    MatTrajectoryWriter mat(dir / (std::string(leaf) + ".mat"));
    replay(t, mat, {});
    mat.add_metrics({{"m", 1.0}});
    H5TrajectoryWriter h5(dir / (std::string(leaf) + ".h5"));
    replay(t, h5, {});
    h5.add_metrics({{"m", 1.0}});
  }
  const std::string a_mat = test::read_text(dir / "a.mat"), a_h5 = test::read_text(dir / "a.h5");
  EXPECT_GT(a_mat.size(), 1000u);
  EXPECT_GT(a_h5.size(), 1000u);
  EXPECT_TRUE(a_mat == test::read_text(dir / "b.mat"));
  EXPECT_TRUE(a_h5 == test::read_text(dir / "b.h5"));
}

TEST(Formats, BadPathsAndFullDisksAreOutputErrors) {
  const test::TempDir dir;
  for (const OutputFormat f : {OutputFormat::mat, OutputFormat::h5}) {
    const std::string name = output_file_name("t", f);
    try {
      (void)open_trajectory_file(f, dir / "no" / "such" / name);
      ADD_FAILURE() << name << " created in a folder that does not exist";
    } catch (const OutputError& e) {
      EXPECT_THAT(e.what(), HasSubstr("no/such/" + name));
    }
    // A disk that is full: /dev/full takes nothing.
    std::filesystem::create_symlink("/dev/full", dir / name);
    try {
      auto w = open_trajectory_file(f, dir / name);
      replay(awkward_table(kRows), *w, {});
      w->add_metrics({});
      ADD_FAILURE() << name << " written to /dev/full";
    } catch (const OutputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(name));
    }
  }
  // A column MATLAB cannot name is refused before the run.
  MatTrajectoryWriter w(dir / "names.mat");
  const std::vector<std::string> bad = {"t_s", "2x"};
  EXPECT_THROW(w.begin(bad, 0), OutputError);
}

// row() of both writers allocates nothing (C++ allocations, counted by counting_new.hpp; HDF5's
// own mallocs inside H5Dwrite, once per 4096 rows, are not C++ and not seen here).
TEST(Formats, RowAllocatesNothing) {
  const test::TempDir dir;
  const Trajectory t = awkward_table(kRows);
  MatTrajectoryWriter mat(dir / "t.mat");
  H5TrajectoryWriter h5(dir / "t.h5");
  mat.begin(t.columns, kRows);
  h5.begin(t.columns, kRows);
  const long before = g_allocations.load();
  for (std::size_t r = 0; r < kRows; ++r) {
    const std::span<const double> row(t.values.data() + r * t.columns.size(), t.columns.size());
    mat.row(row);
    h5.row(row);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  mat.end({});
  h5.end({});
}

// A table (sweep.mat, sweep.h5): numbers with NaN for empty cells, text, a key that is no MATLAB
// name, units, and the incomplete mark of an interrupted sweep.
TEST(Formats, TablesKeepNumbersTextUnitsAndTheIncompleteMark) {
  const test::TempDir dir;
  std::vector<TableColumn> table(3);
  table[0] = {"pid.kp_v_per_m", false, "", {}, {}, {}};
  table[1] = {"max_abs_error_m", true, "m", {}, {}, {}};
  table[2] = {"error", false, "", {}, {}, {}};
  add_text(table[0], "1000", "\"1000\"");
  add_text(table[0], "2e3", "\"2e3\"");
  add_number(table[1], 1.0 / 3.0, "0.3333333333333333");
  add_number(table[1], std::numeric_limits<double>::quiet_NaN(), "");
  add_text(table[2], "", "\"\"");
  add_text(table[2], "diverged at t = 1 s", "\"diverged at t = 1 s\"");
  EXPECT_EQ(table_csv(table),
            "pid.kp_v_per_m,max_abs_error_m,error\n\"1000\",0.3333333333333333,\"\"\n\"2e3\",,"
            "\"diverged at t = 1 s\"\n");
  write_table(OutputFormat::mat, dir / "sweep.mat", table, "interrupted by SIGINT; 1 of 2 runs complete");
  write_table(OutputFormat::h5, dir / "sweep.h5", table, "interrupted by SIGINT; 1 of 2 runs complete");
  EXPECT_THROW(write_table(OutputFormat::csv, dir / "sweep.csv", table, ""), OutputError);
  {
    MatFile f(dir / "sweep.mat");
    ASSERT_NE(f.mat, nullptr);
    matvar_t* e = f.read("max_abs_error_m");
    ASSERT_NE(e, nullptr);
    ASSERT_EQ(e->dims[0], 2u);
    EXPECT_TRUE(same_bits(static_cast<const double*>(e->data)[0], 1.0 / 3.0));
    EXPECT_TRUE(std::isnan(static_cast<const double*>(e->data)[1]));
    matvar_t* kp = f.read("pid_kp_v_per_m");
    ASSERT_NE(kp, nullptr);
    ASSERT_EQ(kp->class_type, MAT_C_CELL);
    EXPECT_EQ(mat_text(Mat_VarGetCell(kp, 1)), "2e3");
    EXPECT_EQ(mat_text(Mat_VarGetCell(f.read("columns"), 0)), "pid.kp_v_per_m");
    EXPECT_EQ(mat_text(Mat_VarGetStructFieldByName(f.read("units"), "max_abs_error_m", 0)), "m");
    EXPECT_EQ(mat_text(f.read("incomplete")), "interrupted by SIGINT; 1 of 2 runs complete");
  }
  const hid_t file = H5Fopen((dir / "sweep.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const std::vector<double> e = h5_column(file, "max_abs_error_m");
  ASSERT_EQ(e.size(), 2u);
  EXPECT_TRUE(same_bits(e[0], 1.0 / 3.0));
  EXPECT_TRUE(std::isnan(e[1]));
  const hid_t d = H5Dopen2(file, "max_abs_error_m", H5P_DEFAULT);
  EXPECT_EQ(h5_string_attribute(d, "unit"), "m");
  H5Dclose(d);
  EXPECT_EQ(h5_string_attribute(file, "incomplete"), "interrupted by SIGINT; 1 of 2 runs complete");
  H5Fclose(file);
}

// A whole run through run_into in each format: the file holds the run's rows and metrics.
TEST(Formats, RunIntoWritesTheRunsRowsAndMetrics) {
  const test::TempDir dir;
  Scenario sc = load_scenario(test::paper_scenario());
  sc.sim.duration_s = 0.5;
  for (const OutputFormat f : {OutputFormat::mat, OutputFormat::h5}) {
    const auto out_dir = dir / std::string(enum_name(output_format_names(), f));
    const RunOutput run = run_into(out_dir, sc, "dobapc", RunOptions{true, nullptr, {}}, f);
    ASSERT_TRUE(run.result.complete);
    EXPECT_TRUE(std::filesystem::exists(out_dir / "metrics.json"));
    EXPECT_FALSE(std::filesystem::exists(out_dir / "trajectory.csv"));
    const Trajectory& t = run.result.trajectory;
    ASSERT_EQ(t.rows(), 501u);
    const std::size_t e = t.column("error_m");
    std::vector<double> error;
    double metric = std::numeric_limits<double>::quiet_NaN();
    const auto it = std::find_if(run.metrics.begin(), run.metrics.end(),
                                 [](const auto& kv) { return kv.first == "max_abs_error_m"; });
    ASSERT_NE(it, run.metrics.end());
    if (f == OutputFormat::mat) {
      MatFile m(out_dir / "trajectory.mat");
      matvar_t* v = m.read("error_m");
      ASSERT_NE(v, nullptr);
      error.assign(static_cast<const double*>(v->data), static_cast<const double*>(v->data) + v->dims[0]);
      matvar_t* field = Mat_VarGetStructFieldByName(m.read("metrics"), "max_abs_error_m", 0);
      ASSERT_NE(field, nullptr);
      metric = *static_cast<const double*>(field->data);
    } else {
      const hid_t file = H5Fopen((out_dir / "trajectory.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
      ASSERT_GE(file, 0);
      error = h5_column(file, "error_m");
      const hid_t a = H5Aopen_by_name(file, "metrics", "max_abs_error_m", H5P_DEFAULT, H5P_DEFAULT);
      H5Aread(a, H5T_NATIVE_DOUBLE, &metric);
      H5Aclose(a);
      H5Fclose(file);
    }
    ASSERT_EQ(error.size(), t.rows());
    for (std::size_t r = 0; r < t.rows(); ++r) ASSERT_TRUE(same_bits(error[r], t.at(r, e))) << r;
    EXPECT_TRUE(same_bits(metric, it->second));
  }
}

}  // namespace
}  // namespace cats
