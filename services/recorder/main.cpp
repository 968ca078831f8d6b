// ecoflight-recorder: subscribes to plant state, energy state, airspeed commands and service status of
// one vehicle and writes one CSV per topic into --output-dir. Stops when the plant ends (after
// its final energy state arrived, at most --drain-timeout later) or on SIGINT/SIGTERM.
#include <ecoflightPubSubTypes.h>
#include <spdlog/spdlog.h>

#include <charconv>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <mutex>

#include "ecoflight/dds/plant_watch.hpp"
#include "ecoflight/dds/service.hpp"
#include "ecoflight/exit_codes.hpp"

namespace {
using namespace ecoflight;
namespace edds = ::ecoflight::dds;

std::string num(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form: bit-exact
  return std::string(buf, r.ptr);
}

template <std::size_t N>
void put(std::ostream& o, const std::array<double, N>& a) {
  for (double v : a) o << ',' << num(v);
}

std::string dir_s;
constexpr int kDepth = 256;  // samples kept per instance until the listener takes them
double drain_timeout_s = 5.0;

int run(edds::ServiceContext& ctx) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir_s, ec);
  if (ec) throw std::runtime_error("cannot create output directory '" + dir_s + "': " + ec.message());
  auto open = [&](const char* name) {
    std::ofstream f(fs::path(dir_s) / name);
    if (!f) throw std::runtime_error(std::string("cannot write ") + (fs::path(dir_s) / name).string());
    return f;
  };
  std::ofstream plant_csv = open("plant_state.csv"), energy_csv = open("energy_state.csv"),
                cmd_csv = open("airspeed_command.csv"), status_csv = open("service_status.csv"), mode_csv = open("mode_command.csv"),
                mission_csv = open("mission_state.csv");
  mode_csv << "step,sim_time_ns,mode,phase,altitude_m,heading_rad,airspeed_mps,trajectory_request_id,target_x_m,target_y_m,command_id\n";
  mission_csv << "step,sim_time_ns,phase,trajectory_request_id,along_track_m,remaining_m,tracking_error_m,predicted_energy_J,"
                 "usable_energy_J,energy_verdict_ok,plan_wait_wall_s,detail\n";
  plant_csv << "step,sim_time_ns,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,phi_rad,theta_rad,psi_rad,p_radps,q_radps,r_radps,"
               "w1_radps,w2_radps,w3_radps,w4_radps,a1_radps2,a2_radps2,a3_radps2,a4_radps2,wind_x_mps,wind_y_mps,wind_z_mps,"
               "airspeed_mps,ground_speed_mps,energy_cvode_eq28_J,mode,phase,airspeed_setpoint_mps,motor_speed_saturated,on_ground,"
               "trajectory_request_id,touchdown_count,touchdown_time_ns,touchdown_vertical_speed_mps,touchdown_horizontal_speed_mps\n";
  energy_csv << "step,sim_time_ns,mode,phase,airspeed_mps,p1_eq28_W,p2_eq28_W,p3_eq28_W,p4_eq28_W,total_power_eq28_W,"
                "energy_eq28_J,energy_hover_eq28_J,energy_takeoff_eq28_J,energy_cruise_eq28_J,energy_landing_eq28_J,"
                "battery_energy_left_J,state_of_charge,downwash,epm_model_Jpm,epm_model_perturbed_Jpm,epm_dv_mps,"
                "epm_gradient_Jpm_per_mps,measured_epm_eq28_Jpm,cruise_energy_per_ground_m_eq28_Jpm,ground_distance_m,"
                "usable_energy_left_fraction,energy_cruise_epm_J\n";
  cmd_csv << "step,sim_time_ns,airspeed_cmd_mps,regulator_active,p_term_mps,i_term_mps,d_term_mps\n";
  status_csv << "service,state,step,sim_time_ns,wall_time_ns,heartbeat_count,exit_code,detail\n";

  std::mutex mutex;
  std::condition_variable cv;
  std::uint64_t last_plant = 0, last_energy = 0, last_cmd = 0;
  bool any_plant = false, any_energy = false, any_cmd = false;
  std::size_t n_plant = 0, n_energy = 0, n_cmd = 0;
  auto& P = ctx.participant;
  edds::PlantWatch plant(P);
  edds::ReaderScope reader_scope(ctx.participant);  // readers die before the state they capture
  P.reader<ecoflight::PlantStatePubSubType>(edds::topic::kPlantState, edds::QosClass::Telemetry, [&](const ecoflight::PlantState& s) {
    std::lock_guard lock(mutex);
    if (any_plant && s.step() <= last_plant) return;  // lockstep re-sends
    plant_csv << s.step() << ',' << s.sim_time_ns();
    put(plant_csv, s.x());
    put(plant_csv, s.last_input_radps2());
    put(plant_csv, s.wind_mps());
    plant_csv << ',' << num(s.airspeed_mps()) << ',' << num(s.ground_speed_mps()) << ',' << num(s.energy_cvode_eq28_J()) << ','
              << static_cast<int>(s.mode()) << ',' << static_cast<int>(s.phase()) << ',' << num(s.airspeed_setpoint_mps()) << ','
              << (s.motor_speed_saturated() ? 1 : 0) << ',' << (s.on_ground() ? 1 : 0) << ',' << s.trajectory_request_id() << ','
              << s.touchdown_count() << ',' << s.touchdown_time_ns() << ',' << num(s.touchdown_vertical_speed_mps()) << ','
              << num(s.touchdown_horizontal_speed_mps()) << '\n';
    last_plant = s.step(), any_plant = true, ++n_plant;
  }, 1, false, kDepth);
  P.reader<ecoflight::EnergyStatePubSubType>(edds::topic::kEnergyState, edds::QosClass::Telemetry, [&](const ecoflight::EnergyState& e) {
    {
      std::lock_guard lock(mutex);
      if (any_energy && e.step() <= last_energy) return;
      energy_csv << e.step() << ',' << e.sim_time_ns() << ',' << static_cast<int>(e.mode()) << ',' << static_cast<int>(e.phase()) << ','
                 << num(e.airspeed_mps());
      put(energy_csv, e.motor_power_eq28_W());
      energy_csv << ',' << num(e.total_power_eq28_W()) << ',' << num(e.energy_eq28_J());
      put(energy_csv, e.energy_phase_eq28_J());
      energy_csv << ',' << num(e.battery_energy_left_J()) << ',' << num(e.state_of_charge()) << ',' << static_cast<int>(e.downwash())
                 << ',' << num(e.epm_model_Jpm()) << ',' << num(e.epm_model_perturbed_Jpm()) << ',' << num(e.epm_dv_mps()) << ','
                 << num(e.epm_gradient_Jpm_per_mps()) << ',' << num(e.measured_epm_eq28_Jpm()) << ','
                 << num(e.cruise_energy_per_ground_m_eq28_Jpm()) << ',' << num(e.ground_distance_m()) << ','
                 << num(e.usable_energy_left_fraction()) << ',' << num(e.energy_cruise_epm_J()) << '\n';
      last_energy = e.step(), any_energy = true, ++n_energy;
    }
    cv.notify_all();
  }, 1, false, kDepth);
  P.reader<ecoflight::AirspeedCommandPubSubType>(edds::topic::kAirspeedCommand, edds::QosClass::Command, [&](const ecoflight::AirspeedCommand& c) {
    std::lock_guard lock(mutex);
    if (any_cmd && c.step() <= last_cmd) return;
    cmd_csv << c.step() << ',' << c.sim_time_ns() << ',' << num(c.airspeed_mps()) << ',' << (c.regulator_active() ? 1 : 0) << ','
            << num(c.p_term_mps()) << ',' << num(c.i_term_mps()) << ',' << num(c.d_term_mps()) << '\n';
    last_cmd = c.step(), any_cmd = true, ++n_cmd;
  }, 1, false, kDepth);
  // Mode commands and mission states change rarely but repeat every mission tick: one row per new
  // command_id, and per mission tick.
  std::uint64_t last_command_id = 0, last_mission_step = 0;
  bool any_mission = false;
  P.reader<ecoflight::ModeCommandPubSubType>(edds::topic::kModeCommand, edds::QosClass::Command, [&](const ecoflight::ModeCommand& c) {
    std::lock_guard lock(mutex);
    if (c.command_id() != 0 && c.command_id() == last_command_id) return;
    last_command_id = c.command_id();
    mode_csv << c.step() << ',' << c.sim_time_ns() << ',' << static_cast<int>(c.mode()) << ',' << static_cast<int>(c.phase()) << ','
             << num(c.altitude_m()) << ',' << num(c.heading_rad()) << ',' << num(c.airspeed_mps()) << ',' << c.trajectory_request_id() << ','
             << num(c.target_x_m()) << ',' << num(c.target_y_m()) << ',' << c.command_id() << '\n';
  }, 1, false, kDepth);
  P.reader<ecoflight::MissionStatePubSubType>(edds::topic::kMissionState, edds::QosClass::Latched, [&](const ecoflight::MissionState& m) {
    std::lock_guard lock(mutex);
    if (any_mission && m.step() <= last_mission_step) return;
    last_mission_step = m.step(), any_mission = true;
    mission_csv << m.step() << ',' << m.sim_time_ns() << ',' << static_cast<int>(m.phase()) << ',' << m.trajectory_request_id() << ','
                << num(m.along_track_m()) << ',' << num(m.remaining_m()) << ',' << num(m.tracking_error_m()) << ','
                << num(m.predicted_energy_J()) << ',' << num(m.usable_energy_J()) << ',' << (m.energy_verdict_ok() ? 1 : 0) << ','
                << num(m.plan_wait_wall_s()) << ",\"" << m.detail() << "\"\n";
  }, 1, false, kDepth);
  P.reader<ecoflight::ServiceStatusPubSubType>(edds::topic::kStatus, edds::QosClass::Latched, [&](const ecoflight::ServiceStatus& s) {
    std::lock_guard lock(mutex);
    status_csv << s.service() << ',' << static_cast<int>(s.state()) << ',' << s.step() << ',' << s.sim_time_ns() << ','
               << s.wall_time_ns() << ',' << s.heartbeat_count() << ',' << s.exit_code() << ",\"" << s.detail() << "\"\n";
  }, 16);
  ctx.heartbeat.set(edds::Heartbeat::State::Running, "");
  spdlog::info("recording vehicle {} into {}", P.settings().vehicle_id, dir_s);
  edds::wait_until([&] { return plant.ended(); });
  int code = exit_code::kOk;
  if (plant.ended() && !plant.finished()) {
    spdlog::info("plant {} at step {}; recorded {} plant states, {} energy states, {} commands", plant.state_name(),
                 plant.final_step(), n_plant, n_energy, n_cmd);
  } else if (plant.ended()) {
    // The plant's last status names its final step: drain until that energy state is written.
    std::unique_lock lock(mutex);
    const bool complete = cv.wait_for(lock, std::chrono::duration<double>(drain_timeout_s), [&] {
      return any_energy && last_energy >= plant.final_step();
    });
    spdlog::info("plant {} at step {}; recorded {} plant states, {} energy states, {} commands", plant.state_name(),
                 plant.final_step(), n_plant, n_energy, n_cmd);
    if (!complete) {
      spdlog::error("final energy state (step {}) not received within {} s (last {})", plant.final_step(), drain_timeout_s,
                    any_energy ? std::to_string(last_energy) : std::string("none"));
      code = exit_code::kFailure;
    }
  }
  std::lock_guard lock(mutex);
  for (auto* f : {&plant_csv, &energy_csv, &cmd_csv, &status_csv, &mode_csv, &mission_csv}) f->flush();
  return code;
}
}  // namespace

int main(int argc, char** argv) {
  return ecoflight::dds::run_service(
      "recorder", "ecoflight recorder: writes the co-simulation topics of one vehicle as CSV", argc, argv,
      [](CLI::App& app) {
        app.add_option("-o,--output-dir", dir_s, "Directory for plant_state.csv, energy_state.csv, airspeed_command.csv, service_status.csv")
            ->required();
        app.add_option("--drain-timeout", drain_timeout_s, "Seconds to wait for the final energy state after the plant ended")
            ->check(CLI::PositiveNumber);
      },
      run);
}
