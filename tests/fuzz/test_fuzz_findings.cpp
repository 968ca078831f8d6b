// Regression tests of what the fuzz targets found (docs/reliability.md, "Bad input, fuzzed"),
// one per finding, each failing before its fix.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "ecoflight/config.hpp"
#include "problem_flags.hpp"

namespace ecoflight {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// fuzz_problem_flags: `custom --x0 free,...` (or nan, inf) gave a NaN initial state that
// ecoflight-plan handed to Ipopt; the service rejects it, the offline planner did not.
TEST(FuzzFindings, PlannerX0MustBeFiniteAndXfFiniteOrFree) {
  trajopt::ProblemFlags f;
  f.mode = "custom";
  const std::string zeros = "0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0";
  trajopt::Problem p;
  std::string err;
  for (const char* bad : {"free", "nan", "inf", "-inf"}) {
    f.x0 = std::string(bad) + ",0,0,0,0,0,0,0,0,0,0,0,0,0,0,0";
    f.xf = zeros;
    EXPECT_FALSE(trajopt::make_problem(f, 50, p, err)) << "--x0 " << f.x0;
    EXPECT_NE(err.find("--x0 entry 1"), std::string::npos) << err;
  }
  f.x0 = zeros;
  f.xf = "inf,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0";
  EXPECT_FALSE(trajopt::make_problem(f, 50, p, err));
  EXPECT_NE(err.find("--xf entry 1"), std::string::npos) << err;
  f.xf = "free,0,0,0,0,0,0,0,0,0,0,0,0,0,0,nan";  // free final entries stay allowed
  ASSERT_TRUE(trajopt::make_problem(f, 50, p, err)) << err;
  EXPECT_TRUE(std::isnan(p.xf[0]) && std::isnan(p.xf[15]));
}

}  // namespace
}  // namespace ecoflight
