#include "wind_model.hpp"

#include <cmath>
#include <numbers>
#include <random>

namespace ecoflight {

WindModel::WindModel(const WindConfig& cfg) : cfg_(cfg) {
  steady_ = Eigen::Vector3d(cfg.steady_x_mps, cfg.steady_y_mps, cfg.steady_z_mps);
  direction_ = Eigen::Vector3d(cfg.gust_direction_x, cfg.gust_direction_y, cfg.gust_direction_z);
  gusts_ = cfg.gust_model == "one_cosine" && cfg.gust_amplitude_mps > 0.0 && direction_.norm() > 0.0;
  if (gusts_) direction_.normalize();
}

double WindModel::gust_scale(std::uint64_t i) const {
  if (!cfg_.gust_random_amplitude) return 1.0;
  if (scales_.size() <= i) {
    // mt19937_64's output sequence is fixed by the standard; the mapping to [0, 1) is ours
    // (std::uniform_real_distribution is implementation-defined), so the value is portable.
    std::mt19937_64 rng(static_cast<std::uint64_t>(cfg_.gust_seed));
    scales_.clear();
    for (std::uint64_t k = 0; k <= i + 16; ++k) scales_.push_back(static_cast<double>(rng() >> 11) * 0x1.0p-53);
  }
  return scales_[i];
}

Eigen::Vector3d WindModel::at(double t_s) const {
  if (!gusts_ || t_s < cfg_.gust_start_s) return steady_;
  const double since = t_s - cfg_.gust_start_s;
  std::uint64_t index = 0;
  double local = since;
  if (cfg_.gust_period_s > 0.0) {
    index = static_cast<std::uint64_t>(std::floor(since / cfg_.gust_period_s));
    local = since - static_cast<double>(index) * cfg_.gust_period_s;
  }
  if (local >= cfg_.gust_length_s) return steady_;
  const double shape = 0.5 * (1.0 - std::cos(2.0 * std::numbers::pi * local / cfg_.gust_length_s));
  return steady_ + direction_ * (cfg_.gust_amplitude_mps * gust_scale(index) * shape);
}

}  // namespace ecoflight
