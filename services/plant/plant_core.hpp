// PlantCore: the simulated vehicle of the co-simulation, without DDS.
//
// One step() advances the 16-state quadrotor (eqs. 12-27) by one simulation step with SUNDIALS
// CVODE, the motor accelerations held constant over the step (zero-order hold). The onboard flight
// controller recomputes them every `controller period` (a whole number of steps) in the active mode:
//   hold       hover at the position where hold was entered
//   cruise     commanded airspeed at constant altitude and heading (corridor line)
//   trajectory track a reference (states + motor accelerations), e.g. an optimizer reply
//   motor      apply the commanded motor accelerations directly
// In cruise without airspeed commands it holds the last airspeed; after plant.command_timeout_s
// (sim time) it falls back to hold.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "ecoflight/config.hpp"
#include "ecoflight/integrator.hpp"
#include "ecoflight/params.hpp"
#include "ecoflight/sim_clock.hpp"
#include "flight_controller.hpp"
#include "wind_model.hpp"

namespace ecoflight {

enum class PlantMode : int { Hold = 0, Cruise, Trajectory, Motor };  // = IDL FlightMode
enum class PlantPhase : int { Hover = 0, Takeoff, Cruise, Landing };  // = IDL FlightPhase

PlantMode flight_mode_from_string(const std::string& name);
const char* to_string(PlantMode m);

/// A reference trajectory (node times from its start, states, motor accelerations).
struct TrajectoryReference {
  std::vector<double> times_s;
  std::vector<std::array<double, 16>> states;
  std::vector<std::array<double, 4>> controls;
};

struct ModeRequest {
  PlantMode mode = PlantMode::Hold;
  PlantPhase phase = PlantPhase::Hover;
  double altitude_m = 0.0;
  double heading_rad = 0.0;
  double airspeed_mps = 0.0;
};

/// What the plant publishes every step.
struct PlantSample {
  std::uint64_t step = 0;
  std::int64_t sim_time_ns = 0;
  std::array<double, 16> x{};
  std::array<double, 4> last_input_radps2{};
  std::array<double, 3> wind_mps{};
  double airspeed_mps = 0.0;
  double ground_speed_mps = 0.0;
  double energy_cvode_eq28_J = 0.0;
  PlantMode mode = PlantMode::Hold;
  PlantPhase phase = PlantPhase::Hover;
  double airspeed_setpoint_mps = 0.0;
  bool motor_speed_saturated = false;
};

class PlantCore {
 public:
  /// Throws std::invalid_argument when the config is inconsistent (e.g. controller period not a
  /// multiple of the step).
  PlantCore(const Vehicle& vehicle, const CosimConfig& cfg);
  ~PlantCore();

  void on_airspeed_command(double airspeed_mps, std::int64_t sim_time_ns);
  void on_mode_command(const ModeRequest& request);
  void on_motor_command(const std::array<double, 4>& accel_radps2, std::int64_t sim_time_ns);
  /// Stores the reference; it is tracked from now on when trajectory mode is wanted (initial mode
  /// `trajectory`, or a ModeRequest for it, possibly before the reference arrived). A reference
  /// alone never takes the vehicle out of another mode (a latched old reply must not). Throws
  /// std::invalid_argument for an inconsistent reference (sizes, non-increasing times).
  void on_trajectory(TrajectoryReference ref);

  /// Advances one step. Throws std::runtime_error when the integration fails or the state turns
  /// non-finite.
  void step();
  PlantSample sample() const;

  const SimClock& clock() const { return clock_; }
  PlantMode mode() const { return mode_; }
  const QuadState<double>& state() const { return integrator_->state(); }
  /// Replaces the state (tests, scenario set-up).
  void reset_state(const QuadState<double>& x);
  std::uint64_t controller_period_steps() const { return ctrl_every_; }
  /// Number of mode changes made by the command timeout (for logging/tests).
  int timeout_fallbacks() const { return timeout_fallbacks_; }

 private:
  void enter(PlantMode m);
  void control();

  Vehicle vehicle_;
  PlantConfig cfg_;
  SimClock clock_;
  std::uint64_t ctrl_every_;
  DynamicsOptions dyn_;
  QuadrotorModel model_;
  WindModel wind_;
  std::unique_ptr<QuadrotorIntegrator> integrator_;
  std::unique_ptr<FlightController> controller_;

  PlantMode mode_ = PlantMode::Hold;
  PlantPhase phase_ = PlantPhase::Hover;
  double airspeed_sp_ = 0.0;
  double altitude_sp_ = 0.0;
  double heading_sp_ = 0.0;
  Eigen::Vector2d corridor_point_ = Eigen::Vector2d::Zero();
  Eigen::Vector3d hold_position_ = Eigen::Vector3d::Zero();
  std::int64_t last_airspeed_cmd_ns_ = 0;
  std::int64_t command_timeout_ns_;
  std::array<double, 4> motor_cmd_{};
  TrajectoryReference traj_;
  bool want_trajectory_ = false;
  std::int64_t traj_start_ns_ = 0;
  QuadInput<double> u_ = QuadInput<double>::Zero();       // held over the next step
  QuadInput<double> last_u_ = QuadInput<double>::Zero();  // held over the step that just ended
  bool saturated_ = false;
  int timeout_fallbacks_ = 0;
};

}  // namespace ecoflight
