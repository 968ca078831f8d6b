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
