// What a service's fault transport (common/src/dds/fault_transport.cpp) logged at its end, and the
// check that it applied the configured fault: shared by the network-fault tests of the cruise
// (tests/cosim) and of the whole mission (tests/mission).
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <iomanip>
#include <iostream>
#include <optional>
#include <regex>
#include <sstream>
#include <string>

namespace ecoflight::test_support {

struct FaultCounts {
  unsigned long long received = 0, selected = 0, dropped = 0, delayed = 0;
  double mean_ms = 0, max_ms = 0;
};

/// The counts of "network faults (...): N datagrams received, ..." in a service's log.
inline std::optional<FaultCounts> fault_counts(const std::string& log) {
  static const std::regex re(
      R"(network faults \(.*\): (\d+) datagrams received, (\d+) of them .*; dropped (\d+) \(.*\), delayed (\d+) \(.*, mean ([0-9.]+) ms, max ([0-9.]+) ms\))");
  std::smatch m;
  if (!std::regex_search(log, m, re)) return std::nullopt;
  return FaultCounts{std::stoull(m[1]), std::stoull(m[2]), std::stoull(m[3]), std::stoull(m[4]), std::stod(m[5]), std::stod(m[6])};
}

/// One service's transport applied the fault: over more than `min_datagrams` user datagrams, the
/// dropped share within 5 standard deviations (binomial) of `drop_percent`, the delays uniform in
/// [0, jitter_ms] (mean within 10 % of jitter/2, maximum above 90 % of the jitter). Prints the counts.
inline void expect_fault_applied(const std::string& service, const std::string& log, double drop_percent, double jitter_ms,
                                 unsigned long long min_datagrams) {
  const auto c = fault_counts(log);
  ASSERT_TRUE(c) << service << " logged no fault counts";
  EXPECT_NE(log.find("network faults injected"), std::string::npos) << service;
  ASSERT_GT(c->selected, min_datagrams) << service;
  const double n = static_cast<double>(c->selected), p = drop_percent / 100;
  const double dropped = 100.0 * static_cast<double>(c->dropped) / n;
  const double delayed = 100.0 * static_cast<double>(c->delayed) / n;
  EXPECT_NEAR(dropped, drop_percent, 500.0 * std::sqrt(p * (1 - p) / n)) << service;
  if (jitter_ms > 0) {
    EXPECT_NEAR(delayed + dropped, 100.0, 1e-9) << service << ": every datagram not dropped is delayed";
    EXPECT_NEAR(c->mean_ms, jitter_ms / 2, jitter_ms / 20) << service;
    EXPECT_LE(c->max_ms, jitter_ms) << service;
    EXPECT_GT(c->max_ms, 0.9 * jitter_ms) << service;
  } else {
    EXPECT_EQ(c->delayed, 0u) << service;
  }
  std::ostringstream o;
  o << std::fixed << std::setprecision(2) << "  " << service << ": " << c->selected << " of " << c->received
    << " datagrams user traffic; dropped " << c->dropped << " (" << dropped << " %), delayed " << c->delayed << " (mean "
    << std::setprecision(1) << c->mean_ms << " ms, max " << c->max_ms << " ms)";
  std::cout << o.str() << std::endl;
}

}  // namespace ecoflight::test_support
