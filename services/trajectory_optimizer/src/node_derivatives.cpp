#include "ecoflight/trajopt/node_derivatives.hpp"

#include <algorithm>
#include <cmath>

namespace ecoflight::trajopt {

namespace {

constexpr int kU = sx::kSize;  // local index of a1
constexpr int kW[4] = {sx::W1, sx::W2, sx::W3, sx::W4};
constexpr double kSigma[4] = {1.0, -1.0, 1.0, -1.0};  // signs in w_bar and the yaw torque

double sgn(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }

/// Quintic ground-support weight and its first two derivatives (see ground_support_weight).
void support_weight(double z, double delta, double& w, double& dw, double& d2w) {
  if (z <= 0.0) {
    w = 1.0, dw = 0.0, d2w = 0.0;
    return;
  }
  if (z >= delta) {
    w = 0.0, dw = 0.0, d2w = 0.0;
    return;
  }
  const double s = z / delta;
  w = 1.0 - s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
  dw = -30.0 * s * s * (1.0 - s) * (1.0 - s) / delta;
  d2w = -60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (delta * delta);
}

/// Everything the rows share at one node.
struct Common {
  double km;        // k_b / m
  double tau;       // T / m
  double cphi, sphi, cth, sth, cpsi, spsi;
  double A, Ap, At, As, App, Apt, Aps, Att, Ats, Ass;  // x-direction factor and partials
  double B, Bp, Bt, Bs, Bpp, Bpt, Bps, Btt, Bts, Bss;  // y-direction factor
  double C, Cp, Ct, Cpp, Cpt, Ctt;                     // z-direction factor cos(phi) cos(theta)
  double kd, ux, uy, uz;
  double w[4];
};

Common common(const double* v, const QuadrotorModel& m, const DynamicsOptions& o) {
  Common c{};
  c.km = m.thrust_factor_Ns2 / m.mass_kg;
  for (int i = 0; i < 4; ++i) c.w[i] = v[kW[i]];
  c.tau = c.km * (c.w[0] * c.w[0] + c.w[1] * c.w[1] + c.w[2] * c.w[2] + c.w[3] * c.w[3]);
  c.cphi = std::cos(v[sx::PHI]), c.sphi = std::sin(v[sx::PHI]);
  c.cth = std::cos(v[sx::THETA]), c.sth = std::sin(v[sx::THETA]);
  c.cpsi = std::cos(v[sx::PSI]), c.spsi = std::sin(v[sx::PSI]);
  const double cf = c.cphi, sf = c.sphi, ct = c.cth, st = c.sth, cs = c.cpsi, ss = c.spsi;
  c.A = cf * st * cs + sf * ss;
  c.Ap = -sf * st * cs + cf * ss;
  c.At = cf * ct * cs;
  c.As = -cf * st * ss + sf * cs;
  c.App = -c.A;
  c.Apt = -sf * ct * cs;
  c.Aps = sf * st * ss + cf * cs;
  c.Att = -cf * st * cs;
  c.Ats = -cf * ct * ss;
  c.Ass = -c.A;
  c.B = cf * st * ss - sf * cs;
  c.Bp = -sf * st * ss - cf * cs;
  c.Bt = cf * ct * ss;
  c.Bs = cf * st * cs + sf * ss;
  c.Bpp = -c.B;
  c.Bpt = -sf * ct * ss;
  c.Bps = -sf * st * cs + cf * ss;
  c.Btt = -cf * st * ss;
  c.Bts = cf * ct * cs;
  c.Bss = -c.B;
  c.C = cf * ct;
  c.Cp = -sf * ct;
  c.Ct = -cf * st;
  c.Cpp = -c.C;
  c.Cpt = sf * st;
  c.Ctt = -c.C;
  c.kd = drag_per_m(m, o.drag);
  c.ux = v[sx::VX] - o.wind_mps.x();
  c.uy = v[sx::VY] - o.wind_mps.y();
  c.uz = v[sx::VZ] - o.wind_mps.z();
  return c;
}

/// The vertical row on a small index set D: net acceleration (eq. 17 or 34 without the ground),
/// its gradient and Hessian over D, then the ground-contact transformation.
struct VerticalRow {
  static constexpr int kMax = 11;
  int n = 0;
  int idx[kMax];
  double value = 0.0;
  double g[kMax] = {};
  double H[kMax][kMax] = {};
  int pos(int var) const {
    for (int i = 0; i < n; ++i)
      if (idx[i] == var) return i;
    return -1;
  }
};

VerticalRow vertical_row(const double* v, const QuadrotorModel& m, const DynamicsOptions& o, const Common& c,
                         bool want_hessian) {
  VerticalRow r;
  auto push = [&r](int var) {
    if (r.pos(var) < 0) r.idx[r.n++] = var;
  };
  push(sx::PHI), push(sx::THETA), push(sx::VZ);
  for (int i = 0; i < 4; ++i) push(kW[i]);
  if (o.landing_incentive) push(sx::X), push(sx::Y), push(sx::Z);
  if (o.ground_contact) push(sx::Z);
  const int iphi = r.pos(sx::PHI), ith = r.pos(sx::THETA), ivz = r.pos(sx::VZ);

  // net = tau C - g G - kd uz |uz|
  double G = 1.0;
  double e[3] = {0.0, 0.0, 0.0}, t = 1.0;
  if (o.landing_incentive) {
    for (int j = 0; j < 3; ++j) e[j] = o.destination_m[j] - v[sx::X + j];
    const double k = o.incentive_decay_rate_pm2;
    t = std::tanh(0.5 * k * (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]));
    G = t;
  }
  r.value = c.tau * c.C - m.gravity_mps2 * G - c.kd * c.uz * std::abs(c.uz);
  r.g[iphi] = c.tau * c.Cp;
  r.g[ith] = c.tau * c.Ct;
  r.g[ivz] = -2.0 * c.kd * std::abs(c.uz);
  for (int i = 0; i < 4; ++i) r.g[r.pos(kW[i])] = 2.0 * c.km * c.w[i] * c.C;
  double dS[3] = {0, 0, 0};
  if (o.landing_incentive) {
    const double k = o.incentive_decay_rate_pm2, sech2 = 1.0 - t * t;
    for (int j = 0; j < 3; ++j) {
      dS[j] = -k * e[j];
      r.g[r.pos(sx::X + j)] += -m.gravity_mps2 * sech2 * dS[j];
    }
  }
  if (want_hessian) {
    r.H[iphi][iphi] = c.tau * c.Cpp;
    r.H[ith][ith] = c.tau * c.Ctt;
    r.H[iphi][ith] = r.H[ith][iphi] = c.tau * c.Cpt;
    r.H[ivz][ivz] = -2.0 * c.kd * sgn(c.uz);
    for (int i = 0; i < 4; ++i) {
      const int iw = r.pos(kW[i]);
      r.H[iw][iw] = 2.0 * c.km * c.C;
      r.H[iw][iphi] = r.H[iphi][iw] = 2.0 * c.km * c.w[i] * c.Cp;
      r.H[iw][ith] = r.H[ith][iw] = 2.0 * c.km * c.w[i] * c.Ct;
    }
    if (o.landing_incentive) {
      const double k = o.incentive_decay_rate_pm2, sech2 = 1.0 - t * t;
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
          const double d2G = sech2 * ((a == b ? k : 0.0) - 2.0 * t * dS[a] * dS[b]);
          r.H[r.pos(sx::X + a)][r.pos(sx::X + b)] += -m.gravity_mps2 * d2G;
        }
    }
  }
  if (o.ground_contact) {
    // a = net + w(z) rho(-net), rho(s) = s (1 + tanh(s / eps)) / 2
    const double eps = o.ground_force_smoothing_mps2;
    double w = 0, dw = 0, d2w = 0;
    support_weight(v[sx::Z], o.ground_contact_height_m, w, dw, d2w);
    const double s = -r.value, th = std::tanh(s / eps), sech2 = 1.0 - th * th;
    const double rho = 0.5 * s * (1.0 + th);
    const double drho = 0.5 * (1.0 + th) + 0.5 * s * sech2 / eps;
    const double d2rho = sech2 / eps - s * th * sech2 / (eps * eps);
    const int iz = r.pos(sx::Z);
    const double a = 1.0 - w * drho;
    if (want_hessian) {
      double Hn[VerticalRow::kMax][VerticalRow::kMax];
      for (int i = 0; i < r.n; ++i)
        for (int j = 0; j < r.n; ++j) Hn[i][j] = a * r.H[i][j] + w * d2rho * r.g[i] * r.g[j];
      for (int i = 0; i < r.n; ++i) {
        Hn[iz][i] -= dw * drho * r.g[i];
        Hn[i][iz] -= dw * drho * r.g[i];
      }
      Hn[iz][iz] += d2w * rho;
      for (int i = 0; i < r.n; ++i)
        for (int j = 0; j < r.n; ++j) r.H[i][j] = Hn[i][j];
    }
    for (int i = 0; i < r.n; ++i) r.g[i] *= a;
    r.g[iz] += dw * rho;
    r.value += w * rho;
  }
  return r;
}

/// Runs every Hessian contribution through `add(row, col, value)` (any order of row/col).
/// Which entries are touched depends on the options only, never on the values, so the same
/// routine records the sparsity pattern.
template <class Add>
void hessian_terms(const double* v, const QuadrotorModel& m, const DynamicsOptions& o, const double* mu, Add&& add) {
  const Common c = common(v, m, o);
  const int angles[3] = {sx::PHI, sx::THETA, sx::PSI};
  // Horizontal rows: tau * F(angles) - kd u |u|, F = A (x) or B (y).
  for (int row : {sx::VX, sx::VY}) {
    const double wt = mu[row];
    const bool isx = row == sx::VX;
    const double F[3] = {isx ? c.Ap : c.Bp, isx ? c.At : c.Bt, isx ? c.As : c.Bs};
    const double FF[3][3] = {{isx ? c.App : c.Bpp, isx ? c.Apt : c.Bpt, isx ? c.Aps : c.Bps},
                             {isx ? c.Apt : c.Bpt, isx ? c.Att : c.Btt, isx ? c.Ats : c.Bts},
                             {isx ? c.Aps : c.Bps, isx ? c.Ats : c.Bts, isx ? c.Ass : c.Bss}};
    const double F0 = isx ? c.A : c.B;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b <= a; ++b) add(angles[a], angles[b], wt * c.tau * FF[a][b]);
    for (int i = 0; i < 4; ++i) {
      add(kW[i], kW[i], wt * 2.0 * c.km * F0);
      for (int a = 0; a < 3; ++a) add(kW[i], angles[a], wt * 2.0 * c.km * c.w[i] * F[a]);
    }
    const double u = isx ? c.ux : c.uy;
    add(row, row, wt * (-2.0 * c.kd * sgn(u)));
  }
  {
    const VerticalRow r = vertical_row(v, m, o, c, true);
    const double wt = mu[sx::VZ];
    for (int i = 0; i < r.n; ++i)
      for (int j = 0; j <= i; ++j) add(r.idx[i], r.idx[j], wt * r.H[i][j]);
  }
  const double p = v[sx::P], q = v[sx::Q], r = v[sx::R];
  (void)p, (void)q, (void)r;
  const double J = m.rotor_inertia_kgm2, kb = m.thrust_factor_Ns2, l = m.arm_m;
  {  // phi'' = a1 q r + (F2 - F4) l / Ix - J q wbar / Ix
    const double wt = mu[sx::P];
    add(sx::Q, sx::R, wt * (m.Iy - m.Iz) / m.Ix);
    const double cw[4] = {0.0, 1.0, 0.0, -1.0};
    for (int i = 0; i < 4; ++i) {
      add(kW[i], sx::Q, wt * (-J / m.Ix) * kSigma[i]);
      add(kW[i], kW[i], wt * 2.0 * kb * l / m.Ix * cw[i]);
    }
  }
  {  // theta'' = a2 p r + (F3 - F1) l / Iy + J p wbar / Iy
    const double wt = mu[sx::Q];
    add(sx::P, sx::R, wt * (m.Iz - m.Ix) / m.Iy);
    const double cw[4] = {-1.0, 0.0, 1.0, 0.0};
    for (int i = 0; i < 4; ++i) {
      add(kW[i], sx::P, wt * (J / m.Iy) * kSigma[i]);
      add(kW[i], kW[i], wt * 2.0 * kb * l / m.Iy * cw[i]);
    }
  }
  {  // psi'' = a3 p q + k_tau (w1^2 - w2^2 + w3^2 - w4^2) / Iz
    const double wt = mu[sx::R];
    add(sx::P, sx::Q, wt * (m.Ix - m.Iy) / m.Iz);
    for (int i = 0; i < 4; ++i) add(kW[i], kW[i], wt * 2.0 * m.drag_factor_Nms2 / m.Iz * kSigma[i]);
  }
}

template <class Set>
void jacobian_terms(const double* v, const QuadrotorModel& m, const DynamicsOptions& o, Set&& set) {
  const Common c = common(v, m, o);
  for (int j = 0; j < 3; ++j) set(sx::X + j, sx::VX + j, 1.0);
  for (int j = 0; j < 3; ++j) set(sx::PHI + j, sx::P + j, 1.0);
  for (int i = 0; i < 4; ++i) set(kW[i], kU + i, 1.0);
  const int angles[3] = {sx::PHI, sx::THETA, sx::PSI};
  for (int row : {sx::VX, sx::VY}) {
    const bool isx = row == sx::VX;
    const double F0 = isx ? c.A : c.B;
    const double F[3] = {isx ? c.Ap : c.Bp, isx ? c.At : c.Bt, isx ? c.As : c.Bs};
    for (int a = 0; a < 3; ++a) set(row, angles[a], c.tau * F[a]);
    for (int i = 0; i < 4; ++i) set(row, kW[i], 2.0 * c.km * c.w[i] * F0);
    set(row, row, -2.0 * c.kd * std::abs(isx ? c.ux : c.uy));
  }
  {
    const VerticalRow r = vertical_row(v, m, o, c, false);
    for (int i = 0; i < r.n; ++i) set(sx::VZ, r.idx[i], r.g[i]);
  }
  const double p = v[sx::P], q = v[sx::Q], r = v[sx::R];
  const double J = m.rotor_inertia_kgm2, kb = m.thrust_factor_Ns2, l = m.arm_m;
  const double wbar = c.w[0] - c.w[1] + c.w[2] - c.w[3];
  {
    const double a1 = (m.Iy - m.Iz) / m.Ix;
    set(sx::P, sx::Q, a1 * r - J / m.Ix * wbar);
    set(sx::P, sx::R, a1 * q);
    const double cw[4] = {0.0, 1.0, 0.0, -1.0};
    for (int i = 0; i < 4; ++i) set(sx::P, kW[i], 2.0 * kb * l / m.Ix * cw[i] * c.w[i] - J / m.Ix * q * kSigma[i]);
  }
  {
    const double a2 = (m.Iz - m.Ix) / m.Iy;
    set(sx::Q, sx::P, a2 * r + J / m.Iy * wbar);
    set(sx::Q, sx::R, a2 * p);
    const double cw[4] = {-1.0, 0.0, 1.0, 0.0};
    for (int i = 0; i < 4; ++i) set(sx::Q, kW[i], 2.0 * kb * l / m.Iy * cw[i] * c.w[i] + J / m.Iy * p * kSigma[i]);
  }
  {
    const double a3 = (m.Ix - m.Iy) / m.Iz;
    set(sx::R, sx::P, a3 * q);
    set(sx::R, sx::Q, a3 * p);
    for (int i = 0; i < 4; ++i) set(sx::R, kW[i], 2.0 * m.drag_factor_Nms2 / m.Iz * kSigma[i] * c.w[i]);
  }
}

}  // namespace

NodeStructure node_structure(const DynamicsOptions& o) {
  // Record at a generic point (the pattern depends on the options only).
  QuadrotorModel m{2.0, 9.8, 1e-5, 1e-7, 0.2, 0.08, 0.09, 0.14, 1e-4, 0.1, 0.12, 1.2};
  double v[kNodeVars];
  for (int i = 0; i < kNodeVars; ++i) v[i] = 0.3 + 0.1 * i;
  bool jac[sx::kSize][kNodeVars] = {};
  jacobian_terms(v, m, o, [&jac](int r, int c, double) { jac[r][c] = true; });
  NodeStructure s;
  for (int r = 0; r < sx::kSize; ++r) {
    jac[r][r] = true;  // the defect's own state
    for (int c = 0; c < kNodeVars; ++c)
      if (jac[r][c]) s.jac_cols[r].push_back(c);
  }
  bool hes[kNodeVars][kNodeVars] = {};
  double mu[sx::kSize];
  for (double& x : mu) x = 1.0;
  hessian_terms(v, m, o, mu, [&hes](int r, int c, double) { hes[std::max(r, c)][std::min(r, c)] = true; });
  // Objective (motor speeds and accelerations) and total tilt (phi, theta) terms.
  for (int i = 0; i < 4; ++i) hes[kW[i]][kW[i]] = hes[kU + i][kU + i] = true;
  hes[sx::PHI][sx::PHI] = hes[sx::THETA][sx::THETA] = hes[sx::THETA][sx::PHI] = true;
  for (int r = 0; r < kNodeVars; ++r)
    for (int c = 0; c <= r; ++c)
      if (hes[r][c]) s.hess_pairs.emplace_back(r, c);
  return s;
}

void node_dynamics(const double* v, const QuadrotorModel& m, const DynamicsOptions& o, double* f, NodeJacobian& J) {
  quadrotor_rhs<double>(v, v + kU, m, o, f);
  for (auto& row : J) row.fill(0.0);
  jacobian_terms(v, m, o, [&J](int r, int c, double val) { J[r][c] = val; });
}

void add_node_hessian(const double* v, const QuadrotorModel& m, const DynamicsOptions& o, const double* mu, NodeHessian& H) {
  hessian_terms(v, m, o, mu, [&H](int r, int c, double val) { H[std::max(r, c)][std::min(r, c)] += val; });
}

}  // namespace ecoflight::trajopt
