// SUNDIALS CVODE (BDF, Newton, dense direct solver). One internal step per call (CV_ONE_STEP),
// the stop time set only where the right-hand side changes, CVodeReInit only at a restart, and
// the output instants in between read from CVODE's own interpolant (CVodeGetDky). Everything is
// allocated in the constructor; the right-hand side callback only wraps N_Vector data in spans.
#include <algorithm>
#include <cmath>

#include <cvode/cvode.h>
#include <fmt/format.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "integrators.hpp"

namespace cats::integrators {
namespace {

class Cvode final : public Integrator {
 public:
  Cvode(const OdeSystem& system, const IntegratorSettings& s, std::span<const double> scale)
      : system_(system), n_(system.size()) {
    setup_ = setup(s, scale);
  }
  Cvode(const Cvode&) = delete;
  Cvode& operator=(const Cvode&) = delete;
  ~Cvode() override {
    if (mem_) CVodeFree(&mem_);
    if (ls_) SUNLinSolFree(ls_);
    if (a_) SUNMatDestroy(a_);
    for (N_Vector v : {y_, abs_, dky_}) {
      if (v) N_VDestroy(v);
    }
    if (ctx_) SUNContext_Free(&ctx_);
  }

  RunStatus restart(double t_s, std::span<const double> z) override {
    if (!setup_.empty()) {
      message_ = setup_;
      return RunStatus::solver_failed;
    }
    std::copy(z.begin(), z.end(), N_VGetArrayPointer(y_));
    const int flag = initialised_ ? CVodeReInit(mem_, t_s, y_) : CVodeInit(mem_, &Cvode::rhs, t_s, y_);
    if (flag != CV_SUCCESS || !configure()) {
      message_ = fmt::format("CVODE could not (re)start at t = {:.6g} s", t_s);
      return RunStatus::solver_failed;
    }
    initialised_ = true;
    stop_set_ = false;
    t_ = t0_ = t_s;
    return RunStatus::ok;
  }

  RunStatus step(double t_stop_s) override {
    if (!stop_set_ || t_stop_s != stop_s_) {
      CVodeSetStopTime(mem_, t_stop_s);
      stop_s_ = t_stop_s;
      stop_set_ = true;
    }
    double t_ret = t_;
    const int flag = CVode(mem_, t_stop_s, y_, &t_ret, CV_ONE_STEP);
    if (flag < 0) {
      message_ = fmt::format("CVODE failed at t = {:.6g} s (flag {}): {}", t_, flag, last_error_);
      switch (flag) {
        case CV_ERR_FAILURE:
        case CV_CONV_FAILURE:
        case CV_TOO_CLOSE: return RunStatus::step_too_small;
        case CV_RHSFUNC_FAIL:
        case CV_REPTD_RHSFUNC_ERR:
        case CV_UNREC_RHSFUNC_ERR: return RunStatus::diverged;
        default: return RunStatus::solver_failed;
      }
    }
    if (flag == CV_TSTOP_RETURN) stop_set_ = false;  // CVODE forgets a stop time once reached
    t0_ = t_;
    t_ = flag == CV_TSTOP_RETURN ? t_stop_s : t_ret;
    ++steps_;
    return RunStatus::ok;
  }

  void state_at(double t_s, std::span<double> z) const override {
    if (t_s == t_) {
      std::copy_n(N_VGetArrayPointer(y_), n_, z.begin());
      return;
    }
    CVodeGetDky(mem_, t_s, 0, dky_);
    std::copy_n(N_VGetArrayPointer(dky_), n_, z.begin());
  }

  [[nodiscard]] double t() const noexcept override { return t_; }
  [[nodiscard]] double t_previous() const noexcept override { return t0_; }
  [[nodiscard]] std::span<const double> state() const noexcept override { return {N_VGetArrayPointer(y_), n_}; }

 private:
  // Returns an empty string or what failed.
  std::string setup(const IntegratorSettings& s, std::span<const double> scale) {
    const auto n = static_cast<sunindextype>(n_);
    if (SUNContext_Create(nullptr, &ctx_) != 0) return "SUNContext_Create failed";
    y_ = N_VNew_Serial(n, ctx_);
    abs_ = N_VNew_Serial(n, ctx_);
    dky_ = N_VNew_Serial(n, ctx_);
    a_ = SUNDenseMatrix(n, n, ctx_);
    if (!y_ || !abs_ || !dky_ || !a_) return "CVODE vector or matrix allocation failed";
    // The serial vector's fused operations (one loop for a linear combination instead of one
    // axpy call per term: CVodeGetDky at each output instant and CVODE's predictor were a fifth
    // of a paper.toml dobapc run). CVODE's own vectors are clones of y_ and inherit them.
    if (N_VEnableFusedOps_Serial(y_, SUNTRUE) != 0 || N_VEnableFusedOps_Serial(dky_, SUNTRUE) != 0) {
      return "CVODE fused vector operations could not be enabled";
    }
    ls_ = SUNLinSol_Dense(y_, a_, ctx_);
    mem_ = CVodeCreate(CV_BDF, ctx_);
    if (!ls_ || !mem_) return "CVODE solver allocation failed";
    for (std::size_t i = 0; i < n_; ++i) N_VGetArrayPointer(abs_)[i] = s.abs_tol * scale[i];
    settings_ = s;
    return {};
  }

  // Settings that need CVodeInit first (once).
  bool configure() {
    if (initialised_) return true;
    const IntegratorSettings& s = settings_;
    return CVodeSetUserData(mem_, this) == CV_SUCCESS && CVodeSVtolerances(mem_, s.rel_tol, abs_) == CV_SUCCESS &&
           CVodeSetLinearSolver(mem_, ls_, a_) == CVLS_SUCCESS && CVodeSetMaxStep(mem_, s.max_step_s) == CV_SUCCESS &&
           CVodeSetInitStep(mem_, std::min(s.step_s, s.max_step_s)) == CV_SUCCESS &&
           CVodeSetMaxNumSteps(mem_, 1000000) == CV_SUCCESS &&
           CVodeSetErrHandlerFn(mem_, &Cvode::on_error, this) == CV_SUCCESS;
  }

  static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
    const auto* self = static_cast<const Cvode*>(user);
    const std::size_t n = self->n_;
    self->system_.rhs(t, std::span<const double>(N_VGetArrayPointer(y), n), std::span<double>(N_VGetArrayPointer(ydot), n));
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(N_VGetArrayPointer(ydot)[i])) return 1;  // recoverable: CVODE retries smaller
    }
    return 0;
  }
  static void on_error(int /*code*/, const char* /*module*/, const char* /*function*/, char* msg, void* user) {
    static_cast<Cvode*>(user)->last_error_ = msg ? msg : "";
  }

  const OdeSystem& system_;
  std::size_t n_;
  IntegratorSettings settings_;
  std::string setup_;
  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr;
  N_Vector abs_ = nullptr;
  N_Vector dky_ = nullptr;
  SUNMatrix a_ = nullptr;
  SUNLinearSolver ls_ = nullptr;
  void* mem_ = nullptr;
  bool initialised_ = false;
  bool stop_set_ = false;
  double stop_s_ = 0.0;
  double t_ = 0.0, t0_ = 0.0;
  std::string last_error_;
};

}  // namespace

std::unique_ptr<Integrator> make_cvode(const OdeSystem& system, const IntegratorSettings& settings,
                                       std::span<const double> scale) {
  return std::make_unique<Cvode>(system, settings, scale);
}

}  // namespace cats::integrators
