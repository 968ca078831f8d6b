// Wind seen by the plant: a steady vector plus discrete 1-cosine gusts (MIL-F-8785C shape
// v(t) = A/2 (1 - cos(2 pi (t - t0) / L))), optionally repeated with seeded random amplitudes.
// Pure function of time and the seed, so lockstep runs are reproducible.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "ecoflight/cosim_config.hpp"

namespace ecoflight {

class WindModel {
 public:
  explicit WindModel(const WindConfig& cfg);
  /// Wind velocity in the earth frame at time t [m/s].
  Eigen::Vector3d at(double t_s) const;
  /// Gust amplitude scale of gust number i (1 without random amplitudes).
  double gust_scale(std::uint64_t i) const;

 private:
  WindConfig cfg_;
  Eigen::Vector3d steady_;
  Eigen::Vector3d direction_;
  bool gusts_ = false;
  mutable std::vector<double> scales_;  // drawn lazily in order, so a scale depends only on (seed, i)
};

}  // namespace ecoflight
