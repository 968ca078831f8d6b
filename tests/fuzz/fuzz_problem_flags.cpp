// Fuzz target: the planners' string parsers — --x0/--xf (parse_state_list), --ipopt
// ("name=value;...", appended to optimizer.ipopt.options and checked by TrajectoryOptimizer), and
// the whole problem command line of ecoflight-plan / ecoflight-plan-client (add_problem_flags +
// make_problem) on fuzzed argv.
// Invariants:
//  - parse_state_list: true gives 16 values that print and parse back to the same bits (NaN for
//    "free"/"nan"); false has a message;
//  - --ipopt: the optimizer either accepts the options or throws a ConfigError naming
//    optimizer.ipopt.options, nothing else;
//  - the command line is a CLI11 usage error or a problem with a finite tf > 0, N in range, a
//    finite initial state and a final state of finite or free (NaN) entries; a make_problem
//    refusal has a message.
#include <cmath>
#include <cstring>

#include "ecoflight/config.hpp"
#include "fuzz_support.hpp"
#include "problem_flags.hpp"

namespace {

using namespace ecoflight;
using namespace ecoflight::trajopt;

bool same(double a, double b) { return (std::isnan(a) && std::isnan(b)) || std::memcmp(&a, &b, sizeof a) == 0; }

void state_list(const std::string& text) {
  QuadState<double> x;
  x.setConstant(-7.0);
  std::string err;
  if (!parse_state_list(text, x, err)) {
    FUZZ_CHECK(!err.empty(), "parse_state_list refused '%s' without a message", text.c_str());
    return;
  }
  std::string printed;
  for (int i = 0; i < sx::kSize; ++i) {
    char buf[64];
    if (std::isnan(x[i]))
      std::snprintf(buf, sizeof buf, "free");
    else
      std::snprintf(buf, sizeof buf, "%.17g", x[i]);
    printed += (i ? "," : "") + std::string(buf);
  }
  QuadState<double> y;
  std::string err2;
  FUZZ_CHECK(parse_state_list(printed, y, err2), "'%s' parsed, its print '%s' does not: %s", text.c_str(), printed.c_str(), err2.c_str());
  for (int i = 0; i < sx::kSize; ++i)
    FUZZ_CHECK(same(x[i], y[i]), "entry %d: %g printed and parsed back as %g", i, x[i], y[i]);
}

void ipopt_options(const std::string& text) {
  static const Config base = default_config();
  OptimizerConfig oc = base.optimizer;
  oc.ipopt.options += ";" + text;
  try {
    const TrajectoryOptimizer opt(Vehicle::from(base.params), oc);
    (void)opt;
  } catch (const ConfigError& e) {
    FUZZ_CHECK(e.key() == "optimizer.ipopt.options", "an --ipopt refusal names key '%s': %s", e.key().c_str(), e.what());
  } catch (const std::exception& e) {
    FUZZ_CHECK(false, "--ipopt '%s' threw a non-ConfigError: %s", text.c_str(), e.what());
  }
}

void command_line(const std::string& text) {
  std::vector<std::string> args{"ecoflight-plan"};
  std::string cur;
  for (char ch : text) {  // one argument per line
    if (ch == '\n') {
      args.push_back(cur);
      cur.clear();
    } else {
      cur += ch;
    }
  }
  if (!cur.empty()) args.push_back(cur);
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  CLI::App app;
  ProblemFlags flags;
  add_problem_flags(app, flags);
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::ParseError&) {
    return;  // a usage error (exit 2 in the planners)
  } catch (const std::exception& e) {
    FUZZ_CHECK(false, "CLI parsing threw a non-ParseError: %s", e.what());
  }
  Problem p;
  std::string err;
  if (!make_problem(flags, 500, p, err)) {
    FUZZ_CHECK(!err.empty(), "make_problem refused without a message");
    return;
  }
  FUZZ_CHECK(std::isfinite(p.tf_s) && p.tf_s > 0.0, "tf %g", p.tf_s);
  FUZZ_CHECK(p.nodes >= TrajectoryService::kMinNodes && p.nodes <= TrajectoryService::kMaxNodes, "N = %d", p.nodes);
  for (int i = 0; i < sx::kSize; ++i) {
    FUZZ_CHECK(std::isfinite(p.x0[i]), "accepted command line gives x0[%d] = %g", i, p.x0[i]);
    FUZZ_CHECK(std::isfinite(p.xf[i]) || std::isnan(p.xf[i]), "accepted command line gives xf[%d] = %g", i, p.xf[i]);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Bytes in(data, size);
  const std::uint8_t which = in.u8() % 3;
  const std::string text = in.rest();
  if (which == 0) state_list(text);
  if (which == 1) ipopt_options(text);
  if (which == 2) command_line(text);
  return 0;
}
