// The hand-derived node derivatives against automatic differentiation of quadrotor_rhs (Jacobian)
// and central differences of the Jacobian (Hessian), with every option combination.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "ecoflight/trajopt/node_derivatives.hpp"

#include <unsupported/Eigen/AutoDiff>

namespace ecoflight::trajopt {
namespace {

using AD = Eigen::AutoDiffScalar<Eigen::Matrix<double, kNodeVars, 1>>;

const Vehicle kPaper = Vehicle::from(Params{});
const QuadrotorModel kModel = QuadrotorModel::from(kPaper);

struct Case {
  const char* name;
  bool incentive, ground;
  BodyDrag drag;
  bool wind;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

DynamicsOptions options_of(const Case& c) {
  DynamicsOptions o;
  o.landing_incentive = c.incentive;
  o.destination_m = Eigen::Vector3d(0.3, -0.2, 0.1);
  o.ground_contact = c.ground;
  o.drag = c.drag;
  if (c.wind) o.wind_mps = Eigen::Vector3d(1.0, -2.0, 0.5);
  return o;
}

std::array<double, kNodeVars> random_point(std::mt19937& rng, bool near_ground) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::array<double, kNodeVars> v{};
  for (int i = 0; i < 3; ++i) v[static_cast<std::size_t>(i)] = 0.5 * U(rng);
  v[sx::Z] = near_ground ? 0.025 + 0.02 * U(rng) : 0.5 + 0.4 * U(rng);
  for (int i = sx::VX; i <= sx::VZ; ++i) v[static_cast<std::size_t>(i)] = 3.0 * U(rng);
  for (int i = sx::PHI; i <= sx::PSI; ++i) v[static_cast<std::size_t>(i)] = 0.3 * U(rng);
  for (int i = sx::P; i <= sx::R; ++i) v[static_cast<std::size_t>(i)] = U(rng);
  for (int i = sx::W1; i <= sx::W4; ++i) v[static_cast<std::size_t>(i)] = 700.0 + 300.0 * U(rng);
  for (int i = 16; i < 20; ++i) v[static_cast<std::size_t>(i)] = 100.0 * U(rng);
  return v;
}

class NodeDerivatives : public ::testing::TestWithParam<Case> {};

TEST_P(NodeDerivatives, JacobianMatchesAutoDiffOfQuadrotorRhs) {
  const DynamicsOptions o = options_of(GetParam());
  const NodeStructure st = node_structure(o);
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const auto v = random_point(rng, trial % 2 == 0);
    double f[sx::kSize];
    NodeJacobian J;
    node_dynamics(v.data(), kModel, o, f, J);
    AD va[kNodeVars], fa[sx::kSize];
    for (int i = 0; i < kNodeVars; ++i) va[i] = AD(v[static_cast<std::size_t>(i)], kNodeVars, i);
    quadrotor_rhs<AD>(va, va + sx::kSize, kModel, o, fa);
    for (int r = 0; r < sx::kSize; ++r) {
      EXPECT_NEAR(f[r], fa[r].value(), 1e-12 * (1.0 + std::abs(f[r])));
      for (int c = 0; c < kNodeVars; ++c) {
        const double ad = fa[r].derivatives()[c];
        EXPECT_NEAR(J[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)], ad, 1e-9 * (1.0 + std::abs(ad)))
            << "row " << r << " col " << c;
        // Every non-zero lies in the declared structure.
        const auto& cols = st.jac_cols[static_cast<std::size_t>(r)];
        if (ad != 0.0) {
          EXPECT_NE(std::find(cols.begin(), cols.end(), c), cols.end()) << "row " << r << " col " << c;
        }
      }
    }
  }
}

TEST_P(NodeDerivatives, HessianMatchesDifferencesOfTheJacobian) {
  const DynamicsOptions o = options_of(GetParam());
  const NodeStructure st = node_structure(o);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int trial = 0; trial < 10; ++trial) {
    const auto v = random_point(rng, trial % 2 == 0);
    double mu[sx::kSize];
    for (double& m : mu) m = U(rng);
    NodeHessian H{};
    add_node_hessian(v.data(), kModel, o, mu, H);
    // d/dv_c of sum_j mu_j J[j][r] by central differences, relative step.
    for (int c = 0; c < kNodeVars; ++c) {
      const double h = 1e-6 * std::max(1.0, std::abs(v[static_cast<std::size_t>(c)]));
      auto vp = v, vm = v;
      vp[static_cast<std::size_t>(c)] += h, vm[static_cast<std::size_t>(c)] -= h;
      double f[sx::kSize];
      NodeJacobian Jp, Jm;
      node_dynamics(vp.data(), kModel, o, f, Jp);
      node_dynamics(vm.data(), kModel, o, f, Jm);
      for (int r = c; r < kNodeVars; ++r) {
        double fd = 0.0;
        for (int j = 0; j < sx::kSize; ++j)
          fd += mu[j] * (Jp[static_cast<std::size_t>(j)][static_cast<std::size_t>(r)] -
                         Jm[static_cast<std::size_t>(j)][static_cast<std::size_t>(r)]) / (2.0 * h);
        const double an = H[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)];
        EXPECT_NEAR(an, fd, 2e-5 * (1.0 + std::abs(fd))) << "H(" << r << "," << c << ")";
        if (std::abs(fd) > 1e-6) {
          const bool in = std::find(st.hess_pairs.begin(), st.hess_pairs.end(), std::pair<int, int>(r, c)) != st.hess_pairs.end();
          EXPECT_TRUE(in) << "H(" << r << "," << c << ") outside the structure";
        }
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Options, NodeDerivatives,
                         ::testing::Values(Case{"plain", false, false, BodyDrag::Body, false},
                                           Case{"incentive", true, false, BodyDrag::Body, false},
                                           Case{"ground", false, true, BodyDrag::Body, false},
                                           Case{"incentive_ground", true, true, BodyDrag::AllSections, false},
                                           Case{"nodrag_wind", false, true, BodyDrag::None, true},
                                           Case{"wind_incentive", true, false, BodyDrag::Body, true}),
                         [](const ::testing::TestParamInfo<Case>& i) { return std::string(i.param.name); });

}  // namespace
}  // namespace ecoflight::trajopt
