// Cost of one EPM evaluation (eq. 2) per downwash method, and of the Root quartic alone.
// Airspeeds sweep 0.5-60 m/s so branch prediction sees the whole range.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "ecoflight/cruise.hpp"

namespace {

using namespace ecoflight;

std::vector<double> airspeeds() {
  std::vector<double> v;
  for (int i = 0; i < 1024; ++i) v.push_back(0.5 + 59.5 * i / 1023.0);
  return v;
}

void BM_Epm(benchmark::State& state, Downwash method) {
  const Vehicle veh = Vehicle::from(Params{});
  const auto speeds = airspeeds();
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(epm_Jpm(veh, speeds[i], method));
    i = (i + 1) & 1023;
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_RootQuartic(benchmark::State& state) {
  const Vehicle veh = Vehicle::from(Params{});
  std::vector<double> s, c;
  for (double v : airspeeds()) {
    const double T = cruise_thrust_N(veh, v);
    s.push_back(std::sin(angle_of_attack_rad(veh, v)));
    c.push_back(T / (2.0 * veh.d.total_disk_area_m2 * veh.p.environment.air_density_kgpm3));
  }
  const auto speeds = airspeeds();
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(solve_root_downwash(speeds[i], s[i], c[i]));
    i = (i + 1) & 1023;
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_EpmOptimum(benchmark::State& state) {
  const Vehicle veh = Vehicle::from(Params{});
  for (auto _ : state) benchmark::DoNotOptimize(epm_minimum(veh, Downwash::Root));
}

}  // namespace

BENCHMARK_CAPTURE(BM_Epm, root, ecoflight::Downwash::Root);
BENCHMARK_CAPTURE(BM_Epm, hover, ecoflight::Downwash::Hover);
BENCHMARK_CAPTURE(BM_Epm, glauert, ecoflight::Downwash::Glauert);
BENCHMARK(BM_RootQuartic);
BENCHMARK(BM_EpmOptimum)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
