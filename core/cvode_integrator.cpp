#include "core/cvode_integrator.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>

#include "core/error.hpp"
#include "core/limiting_state.hpp"
#include "core/text.hpp"

namespace pztsim {
namespace {

/// CVODE's name of a return flag ("CV_TOO_MUCH_WORK"). CVodeGetReturnFlagName
/// returns a malloc'ed copy that the caller frees.
std::string flag_name(int flag) {
  char* name = CVodeGetReturnFlagName(flag);
  if (name == nullptr) return "flag " + std::to_string(flag);
  std::string s(name);
  std::free(name);
  return s;
}

void check(int flag, const char* call) {
  if (flag < 0)
    throw SimulationError(std::string(call) + " failed: " + flag_name(flag) + " (" + std::to_string(flag) + ")");
}

template <class T>
T* check_ptr(T* p, const char* call) {
  if (p == nullptr) throw SimulationError(std::string(call) + " returned NULL");
  return p;
}

struct ContextHandle {
  SUNContext ctx = nullptr;
  ContextHandle() { check(SUNContext_Create(nullptr, &ctx), "SUNContext_Create"); }
  ~ContextHandle() { SUNContext_Free(&ctx); }
  ContextHandle(const ContextHandle&) = delete;
  ContextHandle& operator=(const ContextHandle&) = delete;
};
struct VectorHandle {
  N_Vector v = nullptr;
  VectorHandle(long n, SUNContext c) : v(check_ptr(N_VNew_Serial(n, c), "N_VNew_Serial")) {}
  ~VectorHandle() { N_VDestroy(v); }
  VectorHandle(const VectorHandle&) = delete;
  VectorHandle& operator=(const VectorHandle&) = delete;
  double* data() { return N_VGetArrayPointer(v); }
};
struct MatrixHandle {
  SUNMatrix m = nullptr;
  MatrixHandle(long n, SUNContext c) : m(check_ptr(SUNDenseMatrix(n, n, c), "SUNDenseMatrix")) {}
  ~MatrixHandle() { SUNMatDestroy(m); }
  MatrixHandle(const MatrixHandle&) = delete;
  MatrixHandle& operator=(const MatrixHandle&) = delete;
};
struct LinSolHandle {
  SUNLinearSolver ls = nullptr;
  LinSolHandle(N_Vector y, SUNMatrix a, SUNContext c) : ls(check_ptr(SUNLinSol_Dense(y, a, c), "SUNLinSol_Dense")) {}
  ~LinSolHandle() { SUNLinSolFree(ls); }
  LinSolHandle(const LinSolHandle&) = delete;
  LinSolHandle& operator=(const LinSolHandle&) = delete;
};
struct CvodeHandle {
  void* mem = nullptr;
  explicit CvodeHandle(SUNContext c) : mem(check_ptr(CVodeCreate(CV_BDF, c), "CVodeCreate")) {}
  ~CvodeHandle() { CVodeFree(&mem); }
  CvodeHandle(const CvodeHandle&) = delete;
  CvodeHandle& operator=(const CvodeHandle&) = delete;
};

class CvodeIntegrator final : public Integrator {
 public:
  CvodeIntegrator(HybridSystem& system, const SolverOptions& options)
      : sys_(system),
        n_(system.size()),
        y_(n_, sun_.ctx),
        atol_(n_, sun_.ctx),
        ele_(n_, sun_.ctx),
        ewt_(n_, sun_.ctx),
        a_(n_, sun_.ctx),
        ls_(y_.v, a_.m, sun_.ctx),
        cv_(sun_.ctx),
        rtol_(options.rtol) {
    std::memset(y_.data(), 0, sizeof(double) * static_cast<std::size_t>(n_));
    const auto atol = system.abs_tolerances(options.atol_scale);
    std::copy_n(atol.data(), atol.size(), atol_.data());
    check(CVodeSetErrHandlerFn(cv_.mem, &CvodeIntegrator::on_error, this), "CVodeSetErrHandlerFn");
    check(CVodeInit(cv_.mem, &CvodeIntegrator::f, 0.0, y_.v), "CVodeInit");
    check(CVodeSetUserData(cv_.mem, this), "CVodeSetUserData");
    check(CVodeSVtolerances(cv_.mem, options.rtol, atol_.v), "CVodeSVtolerances");
    check(CVodeSetLinearSolver(cv_.mem, ls_.ls, a_.m), "CVodeSetLinearSolver");
    check(CVodeSetMaxNumSteps(cv_.mem, options.max_steps), "CVodeSetMaxNumSteps");
    if (options.max_step > 0.0) check(CVodeSetMaxStep(cv_.mem, options.max_step), "CVodeSetMaxStep");
    if (sys_.num_guards() > 0) {
      check(CVodeRootInit(cv_.mem, sys_.num_guards(), &CvodeIntegrator::g), "CVodeRootInit");
      auto dir = sys_.directions();
      check(CVodeSetRootDirection(cv_.mem, dir.data()), "CVodeSetRootDirection");
      check(CVodeSetNoInactiveRootWarn(cv_.mem), "CVodeSetNoInactiveRootWarn");
    }
  }

  void restart(double t, const double* x) override {
    // CVodeReInit resets CVODE's counters: bank what they hold first.
    collect_stats(pending_);
    std::copy_n(x, sys_.diagram().num_states(), y_.data());  // x is null when there are no states
    check(CVodeReInit(cv_.mem, t, y_.v), "CVodeReInit");
    reported_ = {};
    t_ = t;
  }

  Outcome advance(double target, double stop, double* x, int* roots) override {
    check(CVodeSetStopTime(cv_.mem, stop), "CVodeSetStopTime");
    double tret = t_;
    error_.clear();
    const int flag = CVode(cv_.mem, target, y_.v, &tret, CV_NORMAL);
    if (pending_exception_) {
      auto e = pending_exception_;
      pending_exception_ = nullptr;
      std::rethrow_exception(e);
    }
    if (flag < 0)
      throw SimulationError(std::string("CVode failed at t = ") + std::to_string(tret) + " s: " + flag_name(flag) +
                                (error_.empty() ? "" : ": " + error_) + limiting_state(flag),
                            flag == CV_TOO_MUCH_WORK ? FailureReason::too_many_steps : FailureReason::solver_error);
    t_ = tret;
    std::copy_n(y_.data(), sys_.diagram().num_states(), x);
    Outcome out;
    out.t = tret;
    if (flag == CV_ROOT_RETURN) {
      out.root = true;
      check(CVodeGetRootInfo(cv_.mem, roots), "CVodeGetRootInfo");
    }
    return out;
  }

  void collect_stats(SimulationStats& s) override {
    long v = 0;
    SimulationStats now;
    check(CVodeGetNumSteps(cv_.mem, &v), "CVodeGetNumSteps");
    now.steps = v;
    check(CVodeGetNumRhsEvals(cv_.mem, &v), "CVodeGetNumRhsEvals");
    now.rhs_evals = v;
    check(CVodeGetNumJacEvals(cv_.mem, &v), "CVodeGetNumJacEvals");
    now.jac_evals = v;
    check(CVodeGetNumNonlinSolvIters(cv_.mem, &v), "CVodeGetNumNonlinSolvIters");
    now.nonlinear_iters = v;
    check(CVodeGetNumErrTestFails(cv_.mem, &v), "CVodeGetNumErrTestFails");
    now.error_test_fails = v;
    if (sys_.num_guards() > 0) {
      check(CVodeGetNumGEvals(cv_.mem, &v), "CVodeGetNumGEvals");
      now.root_evals = v;
    }
    // Growth since the last report (s may be pending_ itself, when banking at a restart).
    s.steps += now.steps - reported_.steps;
    s.rhs_evals += now.rhs_evals - reported_.rhs_evals;
    s.jac_evals += now.jac_evals - reported_.jac_evals;
    s.nonlinear_iters += now.nonlinear_iters - reported_.nonlinear_iters;
    s.error_test_fails += now.error_test_fails - reported_.error_test_fails;
    s.root_evals += now.root_evals - reported_.root_evals;
    reported_ = now;
    if (&s != &pending_) {
      s.steps += pending_.steps;
      s.rhs_evals += pending_.rhs_evals;
      s.jac_evals += pending_.jac_evals;
      s.nonlinear_iters += pending_.nonlinear_iters;
      s.error_test_fails += pending_.error_test_fails;
      s.root_evals += pending_.root_evals;
      pending_ = {};
    }
  }

 private:
  /// For a failure of the error test or of its cost (too much work, repeated error
  /// test or convergence failures, a tolerance below rounding): the state with the
  /// largest weighted local error |e_i| w_i (core/limiting_state.hpp), with its value
  /// at the failure and its atol; for a tolerance below rounding, the state with the
  /// largest |y_i| w_i, whose tolerance is the furthest below the rounding of its
  /// value. Empty for any other failure.
  std::string limiting_state(int flag) {
    const bool accuracy = flag == CV_TOO_MUCH_ACC;
    if (!accuracy && flag != CV_TOO_MUCH_WORK && flag != CV_ERR_FAILURE && flag != CV_CONV_FAILURE) return "";
    check(CVodeGetErrWeights(cv_.mem, ewt_.v), "CVodeGetErrWeights");
    const double* e = y_.data();
    if (!accuracy) {
      check(CVodeGetEstLocalErrors(cv_.mem, ele_.v), "CVodeGetEstLocalErrors");
      e = ele_.data();
    }
    const double* w = ewt_.data();
    const int nx = sys_.diagram().num_states();
    const int i = largest_weighted(e, w, nx);
    if (i < 0) return "";
    if (accuracy)
      return "; the tolerance is below the rounding of " +
             limiting_state_text(sys_.diagram(), i, y_.data()[i], atol_.data()[i]) +
             " (rtol = " + format_value(rtol_, 6) + ")";
    return step_limit_note(sys_.diagram(), e, w, nx, i, y_.data()[i], atol_.data()[i]);
  }

  static int f(double t, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<CvodeIntegrator*>(user);
    try {
      self->sys_.rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
      return 0;
    } catch (...) {
      self->pending_exception_ = std::current_exception();
      return -1;
    }
  }
  static int g(double t, N_Vector y, double* gout, void* user) {
    auto* self = static_cast<CvodeIntegrator*>(user);
    try {
      self->sys_.guards(t, N_VGetArrayPointer(y), gout);
      return 0;
    } catch (...) {
      self->pending_exception_ = std::current_exception();
      return -1;
    }
  }
  static void on_error(int code, const char* module, const char* function, char* msg, void* user) {
    auto* self = static_cast<CvodeIntegrator*>(user);
    if (code < 0)  // warnings (code > 0) are not errors
      self->error_ = std::string(module) + "/" + function + ": " + msg;
  }

  HybridSystem& sys_;
  int n_;
  ContextHandle sun_;
  VectorHandle y_, atol_;
  VectorHandle ele_, ewt_;  ///< estimated local errors and error weights, read on a failure
  MatrixHandle a_;
  LinSolHandle ls_;
  CvodeHandle cv_;
  double rtol_;
  double t_ = 0.0;
  std::string error_;
  std::exception_ptr pending_exception_;
  SimulationStats pending_, reported_;
};

}  // namespace

std::unique_ptr<Integrator> make_cvode_integrator(HybridSystem& system, const SolverOptions& options) {
  return std::make_unique<CvodeIntegrator>(system, options);
}

}  // namespace pztsim
