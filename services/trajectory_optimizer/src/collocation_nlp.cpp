#include "collocation_nlp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ecoflight::trajopt {

using Ipopt::Index;
using Ipopt::Number;

namespace {
constexpr double kInf = 1e19;  // Ipopt's default nlp_{lower,upper}_bound_inf
constexpr int kU = sx::kSize;
}  // namespace

CollocationNlp::CollocationNlp(NlpSetup setup) : s_(std::move(setup)) {
  N_ = s_.N;
  h_ = s_.problem.tf_s / (N_ - 1);
  total_tilt_ = s_.cfg.tilt_constraint == "total_tilt";
  n_ = N_ * kNodeVars;
  m_ = (N_ - 1) * sx::kSize + (total_tilt_ ? N_ : 0);
  st_ = node_structure(s_.dyn);
  int per_defects = 0;
  for (const auto& cols : st_.jac_cols) per_defects += 2 * static_cast<int>(cols.size());
  nnz_jac_ = (N_ - 1) * per_defects + (total_tilt_ ? 2 * N_ : 0);
  nnz_h_ = N_ * static_cast<int>(st_.hess_pairs.size());
  f_.assign(static_cast<std::size_t>(N_) * sx::kSize, 0.0);
  J_.resize(static_cast<std::size_t>(N_));
}

bool CollocationNlp::get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& index_style) {
  n = n_, m = m_, nnz_jac_g = nnz_jac_, nnz_h_lag = nnz_h_;
  index_style = C_STYLE;
  return true;
}

bool CollocationNlp::get_bounds_info(Index, Number* x_l, Number* x_u, Index, Number* g_l, Number* g_u) {
  const bool box = !total_tilt_;
  const double tilt = s_.cfg.max_tilt_rad;
  for (int k = 0; k < N_; ++k) {
    Number* lo = x_l + k * kNodeVars;
    Number* hi = x_u + k * kNodeVars;
    for (int i = 0; i < kNodeVars; ++i) lo[i] = -kInf, hi[i] = kInf;
    lo[sx::Z] = 0.0;
    for (int i = 0; i < 4; ++i) lo[sx::W1 + i] = 0.0, hi[sx::W1 + i] = s_.max_speed;
    if (box) {
      lo[sx::PHI] = lo[sx::THETA] = -tilt;
      hi[sx::PHI] = hi[sx::THETA] = tilt;
    }
    const double t = k == N_ - 1 ? s_.problem.tf_s : k * h_;  // the ends exactly where validate() looks
    for (const MotorSpeedWindow& w : s_.problem.motor_windows)
      if (w.start_s <= t && t <= w.end_s)
        for (int i = 0; i < 4; ++i) hi[sx::W1 + i] = std::min(hi[sx::W1 + i], w.max_speed_radps);
    if (k == 0)
      for (int i = 0; i < sx::kSize; ++i) lo[i] = hi[i] = s_.problem.x0[i];
    if (k == N_ - 1)
      for (int i = 0; i < sx::kSize; ++i)
        if (!std::isnan(s_.problem.xf[i])) lo[i] = hi[i] = s_.problem.xf[i];
  }
  for (int r = 0; r < (N_ - 1) * sx::kSize; ++r) g_l[r] = g_u[r] = 0.0;
  if (total_tilt_)
    for (int k = 0; k < N_; ++k) g_l[(N_ - 1) * sx::kSize + k] = std::cos(tilt), g_u[(N_ - 1) * sx::kSize + k] = kInf;
  return true;
}

kkt::OrderingHint CollocationNlp::ordering_hint() {
  constexpr double kStage = 64.0;  // keys of stage k lie in [64 k, 64 k + 64)
  std::vector<double> xl(static_cast<std::size_t>(n_)), xu(static_cast<std::size_t>(n_)), gl(static_cast<std::size_t>(m_)),
      gu(static_cast<std::size_t>(m_));
  get_bounds_info(n_, xl.data(), xu.data(), m_, gl.data(), gu.data());
  kkt::OrderingHint h;
  h.var_key.resize(static_cast<std::size_t>(n_));
  h.var_fixed.resize(static_cast<std::size_t>(n_));
  h.var_diagonal.resize(static_cast<std::size_t>(n_));
  std::vector<char> hess_diag(kNodeVars, 0);
  for (const auto& [r, c] : st_.hess_pairs)
    if (r == c) hess_diag[static_cast<std::size_t>(r)] = 1;
  for (int k = 0; k < N_; ++k)
    for (int i = 0; i < kNodeVars; ++i) {
      const auto j = static_cast<std::size_t>(k * kNodeVars + i);
      h.var_key[j] = kStage * k + i;
      h.var_fixed[j] = xl[j] == xu[j] ? 1 : 0;
      h.var_diagonal[j] = (hess_diag[static_cast<std::size_t>(i)] || xl[j] > -kInf || xu[j] < kInf) ? 1 : 0;
    }
  h.con_key.resize(static_cast<std::size_t>(m_));
  h.con_equality.resize(static_cast<std::size_t>(m_));
  for (int r = 0; r < m_; ++r) {
    const auto j = static_cast<std::size_t>(r);
    const int defects = (N_ - 1) * sx::kSize;
    h.con_key[j] = r < defects ? kStage * (r / sx::kSize) + kNodeVars + 1 + (r % sx::kSize)
                               : kStage * (r - defects) + kNodeVars + 0.5;  // tilt of node r - defects
    h.con_equality[j] = gl[j] == gu[j] ? 1 : 0;
  }
  return h;
}

std::vector<double> CollocationNlp::initial_guess() const {
  std::vector<double> x(static_cast<std::size_t>(n_), 0.0);
  const auto& p = s_.problem;
  QuadState<double> xf = p.xf;
  for (int i = 0; i < sx::kSize; ++i)
    if (std::isnan(xf[i])) xf[i] = p.x0[i];
  const bool hover = s_.cfg.initial_guess == "hover";
  for (int k = 0; k < N_; ++k) {
    const double s = static_cast<double>(k) / (N_ - 1);
    double* v = x.data() + k * kNodeVars;
    for (int i = 0; i < sx::kSize; ++i) v[i] = (1.0 - s) * p.x0[i] + s * xf[i];
    for (int i = 0; i < 4; ++i) {
      if (hover && k > 0 && k < N_ - 1) v[sx::W1 + i] = std::min(s_.hover_speed, s_.max_speed);
      v[kU + i] = hover ? 0.0 : (xf[sx::W1 + i] - p.x0[sx::W1 + i]) / p.tf_s;
    }
    v[sx::Z] = std::max(v[sx::Z], 0.0);
  }
  if (s_.warm && s_.warm->previous && !s_.warm->previous->t_s.empty()) {
    const Solution& w = *s_.warm->previous;
    const std::size_t M = w.t_s.size();
    for (int k = 0; k < N_; ++k) {
      const double t = s_.warm->time_offset_s + k * h_;
      double* v = x.data() + k * kNodeVars;
      std::size_t j = static_cast<std::size_t>(std::upper_bound(w.t_s.begin(), w.t_s.end(), t) - w.t_s.begin());
      if (j == 0) j = 1;
      if (j >= M) {
        for (int i = 0; i < sx::kSize; ++i) v[i] = w.x[M - 1][i];
        for (int i = 0; i < 4; ++i) v[kU + i] = w.u[M - 1][i];
        continue;
      }
      const double a = (t - w.t_s[j - 1]) / (w.t_s[j] - w.t_s[j - 1]);
      for (int i = 0; i < sx::kSize; ++i) v[i] = (1.0 - a) * w.x[j - 1][i] + a * w.x[j][i];
      for (int i = 0; i < 4; ++i) v[kU + i] = (1.0 - a) * w.u[j - 1][i] + a * w.u[j][i];
    }
  }
  return x;
}

bool CollocationNlp::get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_L, Number* z_U, Index m,
                                        bool init_lambda, Number* lambda) {
  if (init_x) {
    const auto g = initial_guess();
    std::copy(g.begin(), g.end(), x);
  }
  const Solution* w = (s_.warm && s_.warm->previous && s_.warm->multipliers) ? s_.warm->previous : nullptr;
  const bool have = w && !w->lambda.empty() && !w->z_L.empty() && w->t_s.size() >= 2;
  if (init_z || init_lambda) {
    if (!have) return false;  // only asked for when warm_start_init_point is set
    // Multipliers of the node nearest in time (same layout per node).
    const int M = static_cast<int>(w->t_s.size());
    const double hw = w->t_s[1] - w->t_s[0];
    const int mdef_prev = (M - 1) * sx::kSize;
    for (int k = 0; k < N_; ++k) {
      const double t = s_.warm->time_offset_s + k * h_;
      const int j = std::clamp(static_cast<int>(std::lround(t / hw)), 0, M - 1);
      const double ratio = h_ / hw;  // defect multipliers scale with the step (lambda ~ costate * h)
      if (init_z)
        for (int i = 0; i < kNodeVars; ++i) {
          z_L[k * kNodeVars + i] = w->z_L[static_cast<std::size_t>(j * kNodeVars + i)];
          z_U[k * kNodeVars + i] = w->z_U[static_cast<std::size_t>(j * kNodeVars + i)];
        }
      if (init_lambda && k < N_ - 1) {
        const int jd = std::min(j, M - 2);
        for (int i = 0; i < sx::kSize; ++i)
          lambda[k * sx::kSize + i] = w->lambda[static_cast<std::size_t>(jd * sx::kSize + i)] * ratio;
      }
      if (init_lambda && total_tilt_) {
        const std::size_t src = static_cast<std::size_t>(mdef_prev + j);
        lambda[(N_ - 1) * sx::kSize + k] = src < w->lambda.size() ? w->lambda[src] : 0.0;
      }
    }
  }
  (void)n, (void)m;
  return true;
}

double CollocationNlp::state_scale(int i) const {
  const auto& sc = s_.cfg.scaling;
  if (i <= sx::Z) return sc.position;
  if (i <= sx::VZ) return sc.velocity;
  if (i <= sx::PSI) return sc.angle;
  if (i <= sx::R) return sc.rate;
  if (i <= sx::W4) return sc.motor_speed;
  return sc.motor_accel;
}

bool CollocationNlp::get_scaling_parameters(Number& obj_scaling, bool& use_x_scaling, Index, Number* x_scaling,
                                            bool& use_g_scaling, Index, Number* g_scaling) {
  obj_scaling = s_.cfg.scaling.objective;
  use_x_scaling = use_g_scaling = true;
  for (int k = 0; k < N_; ++k)
    for (int i = 0; i < kNodeVars; ++i) x_scaling[k * kNodeVars + i] = state_scale(i);
  for (int k = 0; k < N_ - 1; ++k)
    for (int i = 0; i < sx::kSize; ++i) g_scaling[k * sx::kSize + i] = state_scale(i);
  if (total_tilt_)
    for (int k = 0; k < N_; ++k) g_scaling[(N_ - 1) * sx::kSize + k] = 1.0;
  return true;
}

bool CollocationNlp::eval_f(Index, const Number* x, bool new_x, Number& obj_value) {
  if (new_x) stale_ = true;
  double e = 0.0;
  for (int k = 0; k < N_; ++k) {
    const double* v = x + k * kNodeVars;
    double p = 0.0;
    for (int i = 0; i < 4; ++i) p += s_.power.power_W(v[sx::W1 + i], v[kU + i]);
    e += node_weight(k) * p;
  }
  obj_value = e;
  return true;
}

bool CollocationNlp::eval_grad_f(Index, const Number* x, bool new_x, Number* grad_f) {
  if (new_x) stale_ = true;
  const auto& c = s_.power;
  for (int k = 0; k < N_; ++k) {
    const double* v = x + k * kNodeVars;
    double* g = grad_f + k * kNodeVars;
    const double wk = node_weight(k);
    for (int i = 0; i < kNodeVars; ++i) g[i] = 0.0;
    for (int i = 0; i < 4; ++i) {
      const double w = v[sx::W1 + i];
      g[sx::W1 + i] = wk * (c.c1_Wspr + w * (2.0 * c.c2_Ws2pr2 + w * (3.0 * c.c3_Ws3pr3 + w * 4.0 * c.c4_Ws4pr4)));
      g[kU + i] = wk * 2.0 * c.ca_Ws4pr2 * v[kU + i];
    }
  }
  return true;
}

void CollocationNlp::update_nodes(const double* x) {
  stale_ = false;
  for (int k = 0; k < N_; ++k)
    node_dynamics(x + k * kNodeVars, s_.model, s_.dyn, f_.data() + k * sx::kSize, J_[static_cast<std::size_t>(k)]);
}

bool CollocationNlp::eval_g(Index, const Number* x, bool new_x, Index, Number* g) {
  if (new_x || stale_) update_nodes(x);
  for (int k = 0; k < N_ - 1; ++k) {
    const double* a = x + k * kNodeVars;
    const double* b = a + kNodeVars;
    const double* fa = f_.data() + k * sx::kSize;
    const double* fb = fa + sx::kSize;
    for (int i = 0; i < sx::kSize; ++i) g[k * sx::kSize + i] = b[i] - a[i] - 0.5 * h_ * (fa[i] + fb[i]);
  }
  if (total_tilt_)
    for (int k = 0; k < N_; ++k) {
      const double* v = x + k * kNodeVars;
      g[(N_ - 1) * sx::kSize + k] = std::cos(v[sx::PHI]) * std::cos(v[sx::THETA]);
    }
  return true;
}

bool CollocationNlp::eval_jac_g(Index, const Number* x, bool new_x, Index, Index, Index* iRow, Index* jCol,
                                Number* values) {
  if (values == nullptr) {
    int e = 0;
    for (int k = 0; k < N_ - 1; ++k)
      for (int i = 0; i < sx::kSize; ++i)
        for (int side = 0; side < 2; ++side)
          for (int c : st_.jac_cols[static_cast<std::size_t>(i)]) {
            iRow[e] = k * sx::kSize + i;
            jCol[e] = (k + side) * kNodeVars + c;
            ++e;
          }
    if (total_tilt_)
      for (int k = 0; k < N_; ++k) {
        iRow[e] = (N_ - 1) * sx::kSize + k, jCol[e] = k * kNodeVars + sx::PHI, ++e;
        iRow[e] = (N_ - 1) * sx::kSize + k, jCol[e] = k * kNodeVars + sx::THETA, ++e;
      }
    return true;
  }
  if (new_x || stale_) update_nodes(x);
  int e = 0;
  const double hh = 0.5 * h_;
  for (int k = 0; k < N_ - 1; ++k)
    for (int i = 0; i < sx::kSize; ++i)
      for (int side = 0; side < 2; ++side) {
        const NodeJacobian& J = J_[static_cast<std::size_t>(k + side)];
        const double self = side == 0 ? -1.0 : 1.0;
        for (int c : st_.jac_cols[static_cast<std::size_t>(i)]) values[e++] = (c == i ? self : 0.0) - hh * J[i][c];
      }
  if (total_tilt_)
    for (int k = 0; k < N_; ++k) {
      const double* v = x + k * kNodeVars;
      const double cp = std::cos(v[sx::PHI]), sp = std::sin(v[sx::PHI]), ct = std::cos(v[sx::THETA]),
                   st = std::sin(v[sx::THETA]);
      values[e++] = -sp * ct;
      values[e++] = -cp * st;
    }
  return true;
}

bool CollocationNlp::eval_h(Index, const Number* x, bool, Number obj_factor, Index, const Number* lambda, bool, Index,
                            Index* iRow, Index* jCol, Number* values) {
  const std::size_t P = st_.hess_pairs.size();
  if (values == nullptr) {
    int e = 0;
    for (int k = 0; k < N_; ++k)
      for (const auto& [r, c] : st_.hess_pairs) {
        iRow[e] = k * kNodeVars + r;
        jCol[e] = k * kNodeVars + c;
        ++e;
      }
    return true;
  }
  const auto& pm = s_.power;
  NodeHessian H;
  double mu[sx::kSize];
  for (int k = 0; k < N_; ++k) {
    const double* v = x + k * kNodeVars;
    for (int i = 0; i < sx::kSize; ++i) {
      double l = 0.0;
      if (k > 0) l += lambda[(k - 1) * sx::kSize + i];
      if (k < N_ - 1) l += lambda[k * sx::kSize + i];
      mu[i] = -0.5 * h_ * l;
    }
    for (const auto& [r, c] : st_.hess_pairs) H[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)] = 0.0;
    add_node_hessian(v, s_.model, s_.dyn, mu, H);
    const double wk = obj_factor * node_weight(k);
    for (int i = 0; i < 4; ++i) {
      const double w = v[sx::W1 + i];
      H[sx::W1 + i][sx::W1 + i] += wk * (2.0 * pm.c2_Ws2pr2 + w * (6.0 * pm.c3_Ws3pr3 + w * 12.0 * pm.c4_Ws4pr4));
      H[kU + i][kU + i] += wk * 2.0 * pm.ca_Ws4pr2;
    }
    if (total_tilt_) {
      const double l = lambda[(N_ - 1) * sx::kSize + k];
      const double cp = std::cos(v[sx::PHI]), sp = std::sin(v[sx::PHI]), ct = std::cos(v[sx::THETA]),
                   st = std::sin(v[sx::THETA]);
      H[sx::PHI][sx::PHI] += -l * cp * ct;
      H[sx::THETA][sx::THETA] += -l * cp * ct;
      H[sx::THETA][sx::PHI] += l * sp * st;
    }
    Number* out = values + static_cast<std::size_t>(k) * P;
    for (std::size_t e = 0; e < P; ++e)
      out[e] = H[static_cast<std::size_t>(st_.hess_pairs[e].first)][static_cast<std::size_t>(st_.hess_pairs[e].second)];
  }
  return true;
}

void CollocationNlp::finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number* z_L,
                                       const Number* z_U, Index m, const Number* g, const Number* lambda,
                                       Number obj_value, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) {
  Solution& r = result;
  r.energy_J = obj_value;
  r.t_s.resize(static_cast<std::size_t>(N_));
  r.x.resize(static_cast<std::size_t>(N_));
  r.u.resize(static_cast<std::size_t>(N_));
  for (int k = 0; k < N_; ++k) {
    r.t_s[static_cast<std::size_t>(k)] = k == N_ - 1 ? s_.problem.tf_s : k * h_;
    for (int i = 0; i < sx::kSize; ++i) r.x[static_cast<std::size_t>(k)][i] = x[k * kNodeVars + i];
    for (int i = 0; i < 4; ++i) r.u[static_cast<std::size_t>(k)][i] = x[k * kNodeVars + kU + i];
  }
  r.z_L.assign(z_L, z_L + n);
  r.z_U.assign(z_U, z_U + n);
  r.lambda.assign(lambda, lambda + m);
  double md = 0.0;
  for (int i = 0; i < (N_ - 1) * sx::kSize; ++i) md = std::max(md, std::abs(g[i]));
  r.max_defect = md;
}

bool CollocationNlp::intermediate_callback(Ipopt::AlgorithmMode, Index iter, Number obj_value, Number inf_pr,
                                           Number inf_du, Number mu, Number, Number, Number, Number, Index,
                                           const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) {
  if (s_.progress && *s_.progress) (*s_.progress)(Progress{iter, obj_value, inf_pr, inf_du, mu});
  return true;
}

}  // namespace ecoflight::trajopt
