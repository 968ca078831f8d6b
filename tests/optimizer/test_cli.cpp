// ecoflight-plan end to end: a small custom problem, its summary, CSV and exit codes.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

struct CliRun {
  int exit_code;
  std::string out;
};

CliRun run_exe(const std::string& exe, const std::string& args) {
  const std::string cmd = exe + " " + args + " 2>&1";
  CliRun r{-1, ""};
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) r.out += buf;
  const int st = pclose(p);
  r.exit_code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

CliRun run(const std::string& args) { return run_exe(ECOFLIGHT_PLAN_EXE, args); }

TEST(PlanCli, CustomHopPrintsProgressSummaryAndWritesCsv) {
  const auto csv = (std::filesystem::temp_directory_path() / "ecoflight_plan_cli_test.csv").string();
  const std::string hover = "1145.0746";
  const std::string x0 = "0,0,10,0,0,0,0,0,0,0,0,0," + hover + "," + hover + "," + hover + "," + hover;
  const std::string xf = "5,0,10,0,0,0,free,free,free,free,free,free,free,free,free,free";
  const CliRun r = run("custom --x0 " + x0 + " --xf " + xf + " --tf 5 -N 30 -o " + csv);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("iter"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("status: Solve_Succeeded"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("iterations: "), std::string::npos);
  EXPECT_NE(r.out.find("energy_J: "), std::string::npos);
  EXPECT_NE(r.out.find("solve_time_s: "), std::string::npos);
  std::ifstream in(csv);
  std::string header, row;
  std::getline(in, header);
  EXPECT_EQ(header, "t_s,x,y,z,vx,vy,vz,phi,theta,psi,phi_dot,theta_dot,psi_dot,w1,w2,w3,w4,a1,a2,a3,a4,power_W");
  int rows = 0;
  std::string last;
  while (std::getline(in, row)) ++rows, last = row;
  EXPECT_EQ(rows, 30);
  // 17 significant digits: the final x (5 exactly) prints as "5", a generic value has 17 digits.
  std::stringstream ss(last);
  std::string t, x;
  std::getline(ss, t, ','), std::getline(ss, x, ',');
  EXPECT_EQ(t, "5");
  EXPECT_EQ(x, "5");
  std::filesystem::remove(csv);
}

TEST(PlanCli, BadInputsGiveUsageOrConfigErrors) {
  EXPECT_EQ(run("custom --x0 1,2,3 --xf 1,2,3").exit_code, 2);
  EXPECT_EQ(run("landing --tf -1").exit_code, 2);
  EXPECT_EQ(run("landing --ipopt no_such_option=1").exit_code, 3);
  EXPECT_EQ(run("landing --config /nonexistent.yaml").exit_code, 3);
}

TEST(PlanCli, InfeasibleTakeoffExitsWithFailureAndStatus) {
  const CliRun r = run("takeoff --tf 22 -N 60 -q");
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("status: Infeasible_Problem_Detected"), std::string::npos) << r.out;
}

// Issue 9: a flag value outside its meaning is a usage error naming the flag, not a silent default.
void expect_usage_error(const std::string& exe, const std::string& args, const std::string& flag) {
  const CliRun r = run_exe(exe, args);
  EXPECT_EQ(r.exit_code, 2) << args << ": " << r.out;
  EXPECT_NE(r.out.find(flag), std::string::npos) << args << ": " << r.out;
}

TEST(PlanCli, OutOfMeaningFlagValuesAreUsageErrorsNamingTheFlag) {
  // max_iter=0: before issue 9 these were solved (with a default in place of the value).
  const std::string exe = std::string(ECOFLIGHT_PLAN_EXE) + " --ipopt max_iter=0";
  expect_usage_error(exe, "landing -q -N 0", "--nodes");
  expect_usage_error(exe, "landing -q -N -5", "--nodes");
  expect_usage_error(exe, "landing -q -N 2", "--nodes");
  expect_usage_error(exe, "landing -q --mass -1", "--mass");
  expect_usage_error(exe, "landing -q --mass nan", "--mass");
  expect_usage_error(exe, "landing -q --tf 0", "--tf");
  expect_usage_error(exe, "takeoff -q --takeoff-motor-speed -1", "--takeoff-motor-speed");
  expect_usage_error(exe, "landing -q --print-level -3", "--print-level");
  expect_usage_error(exe, "landing -q --resolve-from -1", "--resolve-from");
  expect_usage_error(exe, "landing -q --motor-window 2,1,5", "--motor-window");
  expect_usage_error(exe, "landing -q --motor-window 0.3,2", "--motor-window");
  expect_usage_error(exe, "landing -q --motor-window 0.3,x,5", "--motor-window");
  expect_usage_error(exe, "landing -q --motor-window 0,1,5", "covers t = 0");  // x0's motors spin at 1172.3 rad/s
}

TEST(PlanCli, BoundOnlyPrintsTheMinimumTimeLandingBoundWithoutSolving) {
  // descent_bound.hpp, measured: 15.268 s with the incentive (the coupled impulse bound binds),
  // 16.022 s without it (the vertical axis: within 0.5 m of the pad; at rest 17.039 s).
  const CliRun on = run("landing --bound-only -q");
  EXPECT_EQ(on.exit_code, 0) << on.out;
  EXPECT_NE(on.out.find("bound: arrival >= 15.268 s"), std::string::npos) << on.out;
  EXPECT_EQ(on.out.find("status:"), std::string::npos) << on.out;
  const CliRun off = run("landing --bound-only -q --incentive off");
  EXPECT_NE(off.out.find("bound: arrival >= 16.022 s, at rest (so tf) >= 17.039 s (vertical: at rest 17.039 s"), std::string::npos) << off.out;
}

#ifdef ECOFLIGHT_PLAN_CLIENT_EXE
TEST(PlanClientCli, OutOfMeaningFlagValuesAreUsageErrorsNamingTheFlag) {
  // --timeout 1: before issue 9 these went on to look for a service (and timed out with 20).
  const std::string exe = ECOFLIGHT_PLAN_CLIENT_EXE;
  expect_usage_error(exe, "landing --timeout 1 -N 0", "--nodes");
  expect_usage_error(exe, "landing --timeout 1 -N -5", "--nodes");
  expect_usage_error(exe, "landing --timeout 1 --mass -1", "--mass");
  expect_usage_error(exe, "landing --timeout 1 --incentive-k -1", "--incentive-k");
  expect_usage_error(exe, "landing --timeout 1 --incentive-k inf", "--incentive-k");
  expect_usage_error(exe, "landing --timeout 1 --request-id 0", "--request-id");
  expect_usage_error(exe, "landing --timeout 0", "--timeout");
}
#endif

}  // namespace
