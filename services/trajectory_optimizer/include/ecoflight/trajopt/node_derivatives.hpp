// Exact first and second derivatives of the 16-state dynamics at one collocation node.
//
// Hand-derived from eqs. (12)-(27) as coded in `ecoflight::quadrotor_rhs` (drag on the
// air-relative velocity, optional landing incentive, optional ground contact). The value returned
// is computed by quadrotor_rhs itself; the tests compare the derivatives with automatic
// differentiation of quadrotor_rhs and Ipopt's derivative checker compares them with differences.
//
// Local variable index of a node: 0..15 the states (sx:: order), 16..19 the inputs a1..a4.
#pragma once

#include <array>
#include <vector>

#include "ecoflight/quadrotor.hpp"

namespace ecoflight::trajopt {

inline constexpr int kNodeVars = sx::kSize + sx::kInputs;  // 20

using NodeJacobian = std::array<std::array<double, kNodeVars>, sx::kSize>;   // J[row][var]
using NodeHessian = std::array<std::array<double, kNodeVars>, kNodeVars>;    // lower triangle used

/// Sparsity of one node: the columns each dynamics row depends on (always including its own
/// state, which the defect adds), and the lower-triangle pairs of the weighted Hessian.
struct NodeStructure {
  std::array<std::vector<int>, sx::kSize> jac_cols;
  std::vector<std::pair<int, int>> hess_pairs;  // (row, col), row >= col
};

/// Structure for the given options (incentive and ground contact add dependencies).
NodeStructure node_structure(const DynamicsOptions& o);

/// f(v) and its Jacobian at node variables v[20]. J is fully overwritten (zeros off-structure).
void node_dynamics(const double* v, const QuadrotorModel& m, const DynamicsOptions& o, double* f, NodeJacobian& J);

/// H += sum_j mu[j] * Hessian(f_j)(v), lower triangle (row >= col) only.
void add_node_hessian(const double* v, const QuadrotorModel& m, const DynamicsOptions& o, const double* mu, NodeHessian& H);

}  // namespace ecoflight::trajopt
