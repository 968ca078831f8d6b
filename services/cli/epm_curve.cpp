// ecoflight-epm: the cruise energy-per-metre curve (paper Figs. 3-4) as CSV on stdout.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <iostream>

#include "ecoflight/config.hpp"
#include "ecoflight/cruise.hpp"
#include "ecoflight/exit_codes.hpp"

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
