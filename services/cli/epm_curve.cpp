// ecoflight-epm: the cruise energy-per-metre curve (paper Figs. 3-4) as CSV on stdout.
// --plant: the same on the plant's own models instead (issue 12), the eq. (28) motor power at the
// level-flight trim of eqs. (12)-(27), so the EPM model's error on the plant is a curve.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <string>

#include "ecoflight/config.hpp"
#include "ecoflight/cruise.hpp"
#include "ecoflight/exit_codes.hpp"
#include "ecoflight/motor.hpp"
#include "ecoflight/quadrotor.hpp"

namespace {
using namespace ecoflight;

/// The plant in steady level flight at one airspeed: level_flight_trim (thrust balances weight and
/// drag, four equal motors), its motor speed and eq. (28) power (four motors at zero acceleration,
/// plus avionics power, as the energy monitor's total).
struct PlantTrim {
  double airspeed_mps, thrust_N, pitch_rad, motor_speed_radps, power_W;
  bool within_omega_max;  // false: the plant cannot hold this airspeed level (it saturates)
};

class PlantCruise {
 public:
  PlantCruise(const Vehicle& v, const Config& c)
      : model_(QuadrotorModel::from(v)),
        drag_(body_drag_from_name(c.cosim.plant.drag_model)),
        power_(MotorPowerModel::from(v)),
        avionics_W_(v.p.energy.avionics_power_W),
        omega_max_radps_(v.p.motor.max_speed_radps) {}

  PlantTrim at(double airspeed_mps) const {
    const QuadState<double> x = level_flight_trim(model_, drag_, airspeed_mps, 0.0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    const double w = x[sx::W1];
    return {airspeed_mps, 4.0 * model_.thrust_factor_Ns2 * w * w, x[sx::THETA], w, 4.0 * power_.power_W(w, 0.0) + avionics_W_,
            w <= omega_max_radps_};
  }

  /// The highest airspeed the plant holds in level flight (motor speed at omega_max), by bisection
  /// on the monotonic trim motor speed; +inf without drag or when even 100 m/s is within reach, NaN
  /// when the plant cannot hover.
  double top_speed_mps() const {
    if (!at(0.0).within_omega_max) return std::numeric_limits<double>::quiet_NaN();
    double lo = 0.0, hi = 100.0;
    if (at(hi).within_omega_max) return std::numeric_limits<double>::infinity();
    while (hi - lo > 1e-9) {
      const double mid = 0.5 * (lo + hi);
      if (at(mid).within_omega_max)
        lo = mid;
      else
        hi = mid;
    }
    return lo;
  }

 private:
  QuadrotorModel model_;
  BodyDrag drag_;
  MotorPowerModel power_;
  double avionics_W_, omega_max_radps_;
};

/// Energy per ground metre of the plant's trim at airspeed V in the along-track wind w: P / (V + w).
double plant_Jpgm(const PlantTrim& t, double tailwind_mps) {
  const double ground = t.airspeed_mps + tailwind_mps;
  return ground > 0.0 ? t.power_W / ground : std::numeric_limits<double>::infinity();
}

struct PlantOptimum {
  double airspeed_mps, Jpgm;
  bool at_top_speed;  // the minimum lies on the end of the range (the envelope): the plant would fly faster if it could
};

/// The minimum of P / (V + w) over the airspeeds the plant holds level, (0, top], on a 1 mm/s grid
/// (dense enough for a report to 0.001 m/s; the curve is smooth). The grid ends exactly at `top`.
/// NaN where there is no such airspeed (top <= 0).
PlantOptimum plant_minimum(const PlantCruise& p, double top_mps, double tailwind_mps) {
  constexpr double kGrid_mps = 1e-3;
  PlantOptimum best{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(), false};
  if (!(top_mps > 0.0)) return best;
  const long n = static_cast<long>(std::ceil(top_mps / kGrid_mps));
  for (long i = 1; i <= n; ++i) {
    const double v = i == n ? top_mps : static_cast<double>(i) * kGrid_mps;
    const double j = plant_Jpgm(p.at(v), tailwind_mps);
    if (j < best.Jpgm) best = {v, j, i == n};
  }
  return best;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace ecoflight;
  CLI::App app{"Print the Kirschstein EPM curve (Root, Hover, Glauert downwash) as CSV on stdout.\n"
               "The EPM-optimal airspeed of each method goes to stderr."};
  double from = 0.5, to = 25.0, step = 0.5;
  std::string config_path;
  bool quiet = false;
  app.add_option("--from", from, "First airspeed [m/s]")->capture_default_str()->check(CLI::NonNegativeNumber);
  app.add_option("--to", to, "Last airspeed [m/s]")->capture_default_str()->check(CLI::NonNegativeNumber);
  app.add_option("--step", step, "Airspeed step [m/s]")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--config", config_path, "YAML config file (defaults: the paper's Tables 1-3)");
  app.add_flag("--quiet", quiet, "Do not report the optima on stderr");
  bool wind = false;
  double wind_from = -9.0, wind_to = 6.0, wind_step = 0.5;
  app.add_flag("--wind", wind,
               "Instead: the energy-per-ground-metre (EPGM) optimum against the along-track wind (tailwind > 0; issue 12), "
               "with energy_monitor.downwash, against flying the calm-air EPM optimum");
  app.add_option("--wind-from", wind_from, "First wind [m/s] (--wind)")->capture_default_str();
  app.add_option("--wind-to", wind_to, "Last wind [m/s] (--wind)")->capture_default_str();
  app.add_option("--wind-step", wind_step, "Wind step [m/s] (--wind)")->capture_default_str()->check(CLI::PositiveNumber);
  bool plant = false;
  app.add_flag("--plant", plant,
               "Instead: the plant's own model, eq. (28) power at its level-flight trim (plant.drag_model, omega_max), per airspeed "
               "(--from/--to/--step) with its optimum and top speed on stderr; with --wind, the plant's optimum per wind against "
               "flying the EPM and EPGM model optima");
  app.set_version_flag("--version", std::string("ecoflight-epm ") + ECOFLIGHT_VERSION);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? exit_code::kOk : exit_code::kUsage;
  }
  if (to < from) {
    std::cerr << "ecoflight-epm: --to (" << to << ") is below --from (" << from << ")\n";
    return exit_code::kUsage;
  }

  Config config;
  try {
    config = config_path.empty() ? default_config() : load_config_file(config_path);
  } catch (const ConfigError& e) {
    std::cerr << "ecoflight-epm: " << e.what() << "\n";
    return exit_code::kConfig;
  }
  const Vehicle v = Vehicle::from(config.params);

  if (plant) {
    if (wind && wind_to < wind_from) {
      std::cerr << "ecoflight-epm: --wind-to (" << wind_to << ") is below --wind-from (" << wind_from << ")\n";
      return exit_code::kUsage;
    }
    const PlantCruise pc(v, config);
    const double top = pc.top_speed_mps();
    if (std::isnan(top)) {
      std::cerr << "ecoflight-epm: the plant cannot hover: its hover motor speed " << pc.at(0.0).motor_speed_radps
                << " rad/s is above motor.max_speed_radps (" << v.p.motor.max_speed_radps << ")\n";
      return exit_code::kConfig;
    }
    // Beyond the top speed the plant cannot fly level: the minimum is sought up to it (without one,
    // e.g. plant.drag_model none, up to 25 m/s or --to, so the answer is finite: the range's end).
    const double reach = std::isfinite(top) ? top : std::max(to, 25.0);
    const char* end_name = std::isfinite(top) ? "the top speed" : "the end of the range searched (no top speed)";
    const Downwash m = downwash_from_string(config.cosim.energy_monitor.downwash);
    const EpmOptimum calm = epm_minimum(v, m);
    if (wind) {
      std::printf("tailwind_mps,plant_optimum_airspeed_mps,plant_optimum_eq28_Jpgm,plant_optimum_at_top_speed,plant_top_speed_mps,"
                  "epm_optimum_airspeed_mps,plant_eq28_Jpgm_at_epm_optimum,epgm_optimum_airspeed_mps,plant_eq28_Jpgm_at_epgm_optimum,"
                  "saving_vs_epm_fraction,saving_vs_epgm_fraction\n");
      const long n = static_cast<long>(std::floor((wind_to - wind_from) / wind_step + 1e-9)) + 1;
      for (long i = 0; i < n; ++i) {
        const double w = wind_from + static_cast<double>(i) * wind_step;
        const PlantOptimum o = plant_minimum(pc, reach, w);
        const EpmOptimum g = epgm_minimum(v, m, w);
        // The model optima as the plant flies them: at the top speed where they lie beyond it.
        const double at_epm = plant_Jpgm(pc.at(std::min(calm.airspeed_mps, reach)), w);
        const double at_epgm = plant_Jpgm(pc.at(std::min(g.airspeed_mps, reach)), w);
        std::printf("%.6g,%.10g,%.10g,%d,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g\n", w, o.airspeed_mps, o.Jpgm, o.at_top_speed ? 1 : 0, top,
                    calm.airspeed_mps, at_epm, g.airspeed_mps, at_epgm, 1.0 - o.Jpgm / at_epm, 1.0 - o.Jpgm / at_epgm);
      }
      return exit_code::kOk;
    }
    std::printf("airspeed_mps,thrust_N,pitch_rad,motor_speed_radps,within_omega_max,power_eq28_W,eq28_Jpm,epm_root_Jpm,epm_root_power_W\n");
    const long count = static_cast<long>(std::floor((to - from) / step + 1e-9)) + 1;
    for (long i = 0; i < count; ++i) {
      const double va = from + static_cast<double>(i) * step;
      const PlantTrim t = pc.at(va);
      const double epm = epm_Jpm(v, va, Downwash::Root);
      std::printf("%.6g,%.10g,%.10g,%.10g,%d,%.10g,%.10g,%.10g,%.10g\n", va, t.thrust_N, t.pitch_rad, t.motor_speed_radps,
                  t.within_omega_max ? 1 : 0, t.power_W, plant_Jpgm(t, 0.0), epm, epm * va);
    }
    if (!quiet) {
      const PlantOptimum o = plant_minimum(pc, reach, 0.0);
      const PlantTrim hover = pc.at(0.0), at_epm = pc.at(calm.airspeed_mps);
      std::fprintf(stderr, "plant top_speed_mps=%.4f (level flight, motors at omega_max=%.1f rad/s; beyond it the trim saturates)\n", top,
                   v.p.motor.max_speed_radps);
      std::fprintf(stderr, "plant hover power_eq28_W=%.2f motor_speed_radps=%.2f\n", hover.power_W, hover.motor_speed_radps);
      std::fprintf(stderr, "plant optimum airspeed_mps=%.4f eq28_Jpm=%.4f power_eq28_W=%.2f%s%s%s\n", o.airspeed_mps, o.Jpgm,
                   pc.at(o.airspeed_mps).power_W, o.at_top_speed ? " (at " : "", o.at_top_speed ? end_name : "",
                   o.at_top_speed ? ": the minimum lies beyond it)" : "");
      std::fprintf(stderr, "plant at the EPM optimum airspeed_mps=%.4f eq28_Jpm=%.4f (EPM model: %.4f; %.2fx); the plant optimum saves %.2f %%\n",
                   calm.airspeed_mps, plant_Jpgm(at_epm, 0.0), calm.epm_Jpm, plant_Jpgm(at_epm, 0.0) / calm.epm_Jpm,
                   100.0 * (1.0 - o.Jpgm / plant_Jpgm(at_epm, 0.0)));
    }
    return exit_code::kOk;
  }

  if (wind) {
    if (wind_to < wind_from) {
      std::cerr << "ecoflight-epm: --wind-to (" << wind_to << ") is below --wind-from (" << wind_from << ")\n";
      return exit_code::kUsage;
    }
    const Downwash m = downwash_from_string(config.cosim.energy_monitor.downwash);
    const EpmOptimum calm = epm_minimum(v, m);
    std::printf("tailwind_mps,epgm_optimum_airspeed_mps,epgm_optimum_Jpm,epm_optimum_airspeed_mps,epgm_at_epm_optimum_Jpm,saving_fraction\n");
    const long n = static_cast<long>(std::floor((wind_to - wind_from) / wind_step + 1e-9)) + 1;
    for (long i = 0; i < n; ++i) {
      const double w = wind_from + static_cast<double>(i) * wind_step;
      const EpmOptimum o = epgm_minimum(v, m, w);
      const double at_calm = epgm_Jpm(v, calm.airspeed_mps, w, m);
      std::printf("%.6g,%.10g,%.10g,%.10g,%.10g,%.10g\n", w, o.airspeed_mps, o.epm_Jpm, calm.airspeed_mps, at_calm,
                  std::isfinite(at_calm) ? 1.0 - o.epm_Jpm / at_calm : 1.0);
    }
    return exit_code::kOk;
  }

  std::printf("airspeed_mps,epm_root_Jpm,epm_hover_Jpm,epm_glauert_Jpm,range_root_m,thrust_N,alpha_rad,w_root_mps\n");
  const long count = static_cast<long>(std::floor((to - from) / step + 1e-9)) + 1;
  for (long i = 0; i < count; ++i) {
    const double va = from + static_cast<double>(i) * step;
    const CruisePoint root = cruise_point(v, va, Downwash::Root);
    std::printf("%.6g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g\n", va, root.epm_Jpm, epm_Jpm(v, va, Downwash::Hover),
                epm_Jpm(v, va, Downwash::Glauert), root.range_m, root.thrust_N, root.alpha_rad, root.downwash_mps);
  }

  if (!quiet) {
    for (Downwash m : {Downwash::Root, Downwash::Hover, Downwash::Glauert}) {
      const EpmOptimum opt = epm_minimum(v, m);
      std::fprintf(stderr, "optimum %-7s airspeed_mps=%.4f epm_Jpm=%.4f range_m=%.1f\n", std::string(to_string(m)).c_str(),
                   opt.airspeed_mps, opt.epm_Jpm, range_m(v, opt.epm_Jpm));
    }
  }
  return exit_code::kOk;
}
