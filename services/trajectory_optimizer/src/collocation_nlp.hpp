// Internal: the Ipopt TNLP of eq. (29) with trapezoidal collocation.
#pragma once

#include <IpTNLP.hpp>

#include <vector>

#include "ecoflight/trajopt/node_derivatives.hpp"
#include "ecoflight/trajopt/trajectory_optimizer.hpp"
#include "stagewise_ldl.hpp"

namespace ecoflight::trajopt {

struct NlpSetup {
  QuadrotorModel model;
  MotorPowerModel power;
  DynamicsOptions dyn;
  OptimizerConfig cfg;
  Problem problem;
  int N = 0;
  double max_speed = 0.0;
  double hover_speed = 0.0;
  const WarmStart* warm = nullptr;
  const ProgressCallback* progress = nullptr;
};

class CollocationNlp : public Ipopt::TNLP {
 public:
  explicit CollocationNlp(NlpSetup setup);

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override;
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m, Ipopt::Number* g_l,
                       Ipopt::Number* g_u) override;
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z, Ipopt::Number* z_L,
                          Ipopt::Number* z_U, Ipopt::Index m, bool init_lambda, Ipopt::Number* lambda) override;
  bool get_scaling_parameters(Ipopt::Number& obj_scaling, bool& use_x_scaling, Ipopt::Index n, Ipopt::Number* x_scaling,
                              bool& use_g_scaling, Ipopt::Index m, Ipopt::Number* g_scaling) override;
  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number& obj_value) override;
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number* grad_f) override;
  bool eval_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m, Ipopt::Number* g) override;
  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m, Ipopt::Index nele_jac,
                  Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) override;
  bool eval_h(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number obj_factor, Ipopt::Index m,
              const Ipopt::Number* lambda, bool new_lambda, Ipopt::Index nele_hess, Ipopt::Index* iRow,
              Ipopt::Index* jCol, Ipopt::Number* values) override;
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x, const Ipopt::Number* z_L,
                         const Ipopt::Number* z_U, Ipopt::Index m, const Ipopt::Number* g, const Ipopt::Number* lambda,
                         Ipopt::Number obj_value, const Ipopt::IpoptData* ip_data,
                         Ipopt::IpoptCalculatedQuantities* ip_cq) override;
  bool intermediate_callback(Ipopt::AlgorithmMode mode, Ipopt::Index iter, Ipopt::Number obj_value, Ipopt::Number inf_pr,
                             Ipopt::Number inf_du, Ipopt::Number mu, Ipopt::Number d_norm,
                             Ipopt::Number regularization_size, Ipopt::Number alpha_du, Ipopt::Number alpha_pr,
                             Ipopt::Index ls_trials, const Ipopt::IpoptData* ip_data,
                             Ipopt::IpoptCalculatedQuantities* ip_cq) override;

  /// Filled by finalize_solution (states, controls, multipliers, energy, max defect).
  Solution result;
  int num_vars() const { return n_; }
  int num_cons() const { return m_; }
  /// Stage-wise elimination order of the KKT rows for the stagewise solver: node k's variables,
  /// then node k's tilt constraint (total_tilt), then the defects of interval k.
  kkt::OrderingHint ordering_hint();
  /// The initial guess (primal) this NLP starts from.
  std::vector<double> initial_guess() const;

 private:
  void update_nodes(const double* x);
  double node_weight(int k) const { return (k == 0 || k == N_ - 1) ? 0.5 * h_ : h_; }
  double state_scale(int local) const;

  NlpSetup s_;
  int N_;
  double h_;
  bool total_tilt_;
  int n_, m_;
  NodeStructure st_;
  int nnz_jac_, nnz_h_;
  std::vector<double> f_;             // N x 16
  std::vector<NodeJacobian> J_;       // N
  bool stale_ = true;                 // f_/J_ not computed at the current x (x changed in eval_f)
};

}  // namespace ecoflight::trajopt
