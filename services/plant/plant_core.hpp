// PlantCore: the simulated vehicle of the co-simulation, without DDS.
//
// One step() advances the 16-state quadrotor (eqs. 12-27) by one simulation step with SUNDIALS
// CVODE, the motor accelerations held constant over the step (zero-order hold). The onboard flight
// controller recomputes them every `controller period` (a whole number of steps) in the active mode:
//   hold       hover at the position where hold was entered
//   cruise     commanded airspeed at constant altitude and heading (corridor line)
//   trajectory track a reference (states + motor accelerations), e.g. an optimizer reply
//   motor      apply the commanded motor accelerations directly
//   idle       on the ground, motors spinning down to rest (before take-off, after touchdown)
//   land       hold the horizontal position, descend ever slower (plant.land_*), and go idle on
//              touchdown (a land detector, as autopilots have)
// In cruise without airspeed commands it holds the last airspeed; after plant.command_timeout_s
// (sim time) it falls back to hold.
//
// Ground (plant.ground_contact): the plane z = 0 carries the weight the rotors do not (the smooth
// support of ecoflight::ground_normal_acceleration, the optimizer's model), and an impact is
// inelastic: when a step ends below z = 0 the vehicle is put on the ground at rest, level, and the
// vertical speed it hit the ground with is recorded (touchdown()).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ecoflight/config.hpp"
#include "ecoflight/integrator.hpp"
#include "ecoflight/params.hpp"
#include "ecoflight/sim_clock.hpp"
#include "flight_controller.hpp"
#include "wind_model.hpp"

namespace ecoflight {

enum class PlantMode : int { Hold = 0, Cruise, Trajectory, Motor, Idle, Land };  // = IDL FlightMode
enum class PlantPhase : int { Hover = 0, Takeoff, Cruise, Landing };  // = IDL FlightPhase

PlantMode flight_mode_from_string(const std::string& name);
const char* to_string(PlantMode m);

/// A reference trajectory (node times from its start, states, motor accelerations).
struct TrajectoryReference {
  std::uint64_t request_id = 0;      // the optimizer request it answers (0: anonymous)
  std::int64_t start_time_ns = -1;   // sim time of node 0 (< 0: the time trajectory mode is entered)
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
  std::uint64_t trajectory_request_id = 0;  // trajectory mode: the reference to track (0: the latest)
  std::int64_t trajectory_start_time_ns = -1;  // trajectory mode: sim time of its t = 0 (< 0: the reference's own)
  // hold, land: the horizontal position to keep (NaN: where the mode is entered)
  double target_x_m = std::numeric_limits<double>::quiet_NaN();
  double target_y_m = std::numeric_limits<double>::quiet_NaN();
};

/// The last impact on the ground.
struct Touchdown {
  std::uint32_t count = 0;           // impacts so far
  std::int64_t sim_time_ns = 0;      // time of the last one
  double vertical_speed_mps = 0.0;   // downward speed it hit the ground with (>= 0)
  double horizontal_speed_mps = 0.0;
  std::array<double, 2> position_m{};  // x, y where it came to rest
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
  bool on_ground = false;
  std::uint64_t trajectory_request_id = 0;  // reference being tracked (trajectory mode), else 0
  Touchdown touchdown;
};

class PlantCore {
 public:
  /// Throws std::invalid_argument when the config is inconsistent (e.g. controller period not a
  /// multiple of the step).
  PlantCore(const Vehicle& vehicle, const CosimConfig& cfg);
  ~PlantCore();

  /// Airspeed commands (and cruise mode requests) above this are refused (kMaxAirspeed_mps).
  static constexpr double kMaxAirspeedCommand_mps = kMaxAirspeed_mps;
  void on_airspeed_command(double airspeed_mps, std::int64_t sim_time_ns);
  void on_mode_command(const ModeRequest& request);
  /// A mode command that applies at `step` (the mission's): queued, and applied by
  /// apply_due_commands() once the plant is at that step (at once for a past step). A non-zero
  /// `command_id` equal to the last one applied or queued is a repeat and ignored.
  void queue_mode_command(std::uint64_t step, std::uint64_t command_id, const ModeRequest& request);
  /// Applies the queued commands due at the current step, in step order (arrival order within a
  /// step), whatever order they arrived in. Returns how many.
  int apply_due_commands();
  std::uint64_t last_command_id() const { return last_command_id_; }
  void on_motor_command(const std::array<double, 4>& accel_radps2, std::int64_t sim_time_ns);
  /// Stores the reference (the last kKeptReferences are kept, by request id); it is tracked from
  /// now on when trajectory mode is wanted for it (initial mode `trajectory`, or a ModeRequest
  /// naming its request id or 0, possibly before the reference arrived). A reference alone never
  /// takes the vehicle out of another mode (a latched old reply must not). Throws
  /// std::invalid_argument for an inconsistent reference (sizes, non-increasing times, a non-finite value).
  void on_trajectory(TrajectoryReference ref);
  /// Trajectory mode was requested for this request id, but its reference has not arrived: the
  /// vehicle holds meanwhile (lockstep: the plant does not advance until it is there).
  std::optional<std::uint64_t> awaited_trajectory() const;
  static constexpr std::size_t kKeptReferences = 4;

  /// Advances one step. Throws std::runtime_error when the integration fails or the state turns
  /// non-finite.
  void step();
  PlantSample sample() const;

  const SimClock& clock() const { return clock_; }
  PlantMode mode() const { return mode_; }
  bool on_ground() const { return on_ground_; }
  const Touchdown& touchdown() const { return touchdown_; }
  const QuadState<double>& state() const { return integrator_->state(); }
  /// Replaces the state (tests, scenario set-up).
  void reset_state(const QuadState<double>& x);
  std::uint64_t controller_period_steps() const { return ctrl_every_; }
  /// Number of mode changes made by the command timeout (for logging/tests).
  int timeout_fallbacks() const { return timeout_fallbacks_; }

 private:
  void enter(PlantMode m);
  void control();
  bool start_tracking(std::uint64_t request_id, std::int64_t start_time_ns);  // false when that reference is not stored
  void ground_impact();

  Vehicle vehicle_;
  PlantConfig cfg_;
  SimClock clock_;
  std::uint64_t ctrl_every_;
  DynamicsOptions dyn_;
  QuadrotorModel model_;
  WindModel wind_;
  std::unique_ptr<QuadrotorIntegrator> integrator_;
  std::unique_ptr<FlightController> controller_;

  static constexpr double kOnGroundHeight_m = 1e-3;   // on_ground: z at most this
  static constexpr double kOnGroundSpeed_mps = 0.05;  // ... and |z'| at most this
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
  std::deque<TrajectoryReference> refs_;  // newest last
  TrajectoryReference traj_;               // being tracked
  bool want_trajectory_ = false;
  std::uint64_t wanted_request_id_ = 0;    // with want_trajectory_: 0 = the latest reference
  std::int64_t wanted_start_ns_ = -1;      // ... and its start time (< 0: the reference's own)
  std::int64_t traj_start_ns_ = 0;
  bool on_ground_ = false;
  Touchdown touchdown_;
  struct QueuedCommand {
    std::uint64_t step, command_id;
    ModeRequest request;
  };
  std::deque<QueuedCommand> queued_;
  std::uint64_t last_command_id_ = 0;  // applied or queued
  QuadInput<double> u_ = QuadInput<double>::Zero();       // held over the next step
  QuadInput<double> last_u_ = QuadInput<double>::Zero();  // held over the step that just ended
  bool saturated_ = false;
  int timeout_fallbacks_ = 0;
  bool command_loss_hold_ = false;          // hovering because airspeed commands stopped (cruise again when they return)
  std::int64_t command_loss_descent_ns_ = 0;
};

}  // namespace ecoflight
