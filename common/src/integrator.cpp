#include "ecoflight/integrator.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <array>
#include <stdexcept>
#include <string>

namespace ecoflight {

namespace {
constexpr int kAugmented = sx::kSize + 1;  // 16 states + energy

void require(int flag, const char* what) {
  if (flag < 0) throw std::runtime_error(std::string("CVODE: ") + what + " failed with flag " + std::to_string(flag));
}
}  // namespace

struct QuadrotorIntegrator::Impl {
  QuadrotorModel model;
  MotorPowerModel power;
  DynamicsOptions options;
  IntegratorTolerances tol;
  SUNContext ctx = nullptr;
  N_Vector y = nullptr;
  SUNMatrix A = nullptr;
  SUNLinearSolver LS = nullptr;
  void* mem = nullptr;
  const InputFunction* input = nullptr;  // valid during advance()
  QuadInput<double> held = QuadInput<double>::Zero();
  long rhs_count = 0;
  bool initialised = false;

  static int rhs(realtype t, N_Vector yv, N_Vector ydot, void* user) {
    auto* self = static_cast<Impl*>(user);
    ++self->rhs_count;
    const double* x = N_VGetArrayPointer(yv);
    double* f = N_VGetArrayPointer(ydot);
    const QuadInput<double> u = self->input ? (*self->input)(t) : self->held;
    quadrotor_rhs<double>(x, u.data(), self->model, self->options, f);
    std::array<double, 4> w{x[sx::W1], x[sx::W2], x[sx::W3], x[sx::W4]}, a{u[0], u[1], u[2], u[3]};
    f[sx::kSize] = self->power.total_power_W(w, a);
    return 0;
  }

  void init(double t0) {
    if (!initialised) {
      require(CVodeInit(mem, rhs, t0, y), "CVodeInit");
      require(CVodeSStolerances(mem, tol.relative, tol.absolute), "CVodeSStolerances");
      require(CVodeSetUserData(mem, this), "CVodeSetUserData");
      require(CVodeSetLinearSolver(mem, LS, A), "CVodeSetLinearSolver");
      require(CVodeSetMaxNumSteps(mem, tol.max_steps), "CVodeSetMaxNumSteps");
      if (tol.max_step_s > 0.0) require(CVodeSetMaxStep(mem, tol.max_step_s), "CVodeSetMaxStep");
      initialised = true;
    } else {
      require(CVodeReInit(mem, t0, y), "CVodeReInit");
    }
  }
};

QuadrotorIntegrator::QuadrotorIntegrator(const QuadrotorModel& model, const MotorPowerModel& power,
                                         const DynamicsOptions& options, const IntegratorTolerances& tolerances)
    : impl_(std::make_unique<Impl>()) {
  impl_->model = model;
  impl_->power = power;
  impl_->options = options;
  impl_->tol = tolerances;
  require(SUNContext_Create(nullptr, &impl_->ctx), "SUNContext_Create");
  impl_->y = N_VNew_Serial(kAugmented, impl_->ctx);
  impl_->A = SUNDenseMatrix(kAugmented, kAugmented, impl_->ctx);
  impl_->LS = SUNLinSol_Dense(impl_->y, impl_->A, impl_->ctx);
  impl_->mem = CVodeCreate(CV_BDF, impl_->ctx);
  if (!impl_->y || !impl_->A || !impl_->LS || !impl_->mem) throw std::runtime_error("CVODE: allocation failed");
  reset(0.0, QuadState<double>::Zero(), 0.0);
}

QuadrotorIntegrator::~QuadrotorIntegrator() {
  if (!impl_) return;
  CVodeFree(&impl_->mem);
  SUNLinSolFree(impl_->LS);
  SUNMatDestroy(impl_->A);
  N_VDestroy(impl_->y);
  SUNContext_Free(&impl_->ctx);
}

void QuadrotorIntegrator::reset(double t_s, const QuadState<double>& x, double energy_J) {
  t_s_ = t_s;
  x_ = x;
  energy_J_ = energy_J;
  double* y = N_VGetArrayPointer(impl_->y);
  for (int i = 0; i < sx::kSize; ++i) y[i] = x[i];
  y[sx::kSize] = energy_J;
  impl_->init(t_s);
}

void QuadrotorIntegrator::set_options(const DynamicsOptions& options) {
  impl_->options = options;
  reset(t_s_, x_, energy_J_);  // a change of the right-hand side is a discontinuity: restart
}

void QuadrotorIntegrator::advance(double t_end_s, const QuadInput<double>& u) {
  if (u != impl_->held) {
    impl_->held = u;
    reset(t_s_, x_, energy_J_);  // the input jumps at step boundaries (zero-order hold)
  }
  impl_->input = nullptr;
  if (t_end_s <= t_s_) return;
  integrate_to(t_end_s);
}

void QuadrotorIntegrator::advance_with(double t_end_s, const InputFunction& u) {
  if (t_end_s <= t_s_) return;
  impl_->input = &u;
  reset(t_s_, x_, energy_J_);
  try {
    integrate_to(t_end_s);
  } catch (...) {
    impl_->input = nullptr;
    throw;
  }
  impl_->input = nullptr;
}

void QuadrotorIntegrator::integrate_to(double t_end_s) {
  require(CVodeSetStopTime(impl_->mem, t_end_s), "CVodeSetStopTime");
  realtype t = t_s_;
  require(CVode(impl_->mem, t_end_s, impl_->y, &t, CV_NORMAL), "CVode");
  const double* y = N_VGetArrayPointer(impl_->y);
  for (int i = 0; i < sx::kSize; ++i) x_[i] = y[i];
  energy_J_ = y[sx::kSize];
  t_s_ = t;
}

long QuadrotorIntegrator::rhs_evaluations() const { return impl_->rhs_count; }

}  // namespace ecoflight
