// The recorder's output files as the multi-process tests read them (tests/recorder, the
// mission's restart tests): a per-step CSV, its whole-line check, gaps.csv, and the holes of a
// step sequence.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "text.hpp"

namespace ecoflight::test_support {

inline std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream in(line);
  while (std::getline(in, cur, ',')) out.push_back(cur);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

/// A recorder CSV: raw text, header, rows (numeric files, no quoted commas), first-column steps.
struct Csv {
  std::string text;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<std::uint64_t> steps;
};
inline Csv read_csv(const std::filesystem::path& p) {
  Csv c;
  c.text = read_file(p);
  std::istringstream in(c.text);
  std::string line;
  if (std::getline(in, line)) c.header = split(line);
  while (std::getline(in, line)) {
    c.rows.push_back(split(line));
    c.steps.push_back(std::stoull(c.rows.back().at(0)));
  }
  return c;
}

/// Every line complete (the file ends in '\n'), every row as wide as the header, steps strictly increasing.
inline void check_whole_rows(const std::filesystem::path& p, const Csv& c) {
  ASSERT_FALSE(c.text.empty()) << p;
  EXPECT_EQ(c.text.back(), '\n') << p << " ends in a partial line";
  for (std::size_t i = 0; i < c.rows.size(); ++i) ASSERT_EQ(c.rows[i].size(), c.header.size()) << p << " row " << i + 1;
  for (std::size_t i = 1; i < c.steps.size(); ++i)
    ASSERT_LT(c.steps[i - 1], c.steps[i]) << p << ": step " << c.steps[i] << " after " << c.steps[i - 1] << " (duplicate or disorder)";
}

struct Gap {
  std::string topic, reason;
  std::uint64_t first, last, count;
};
inline std::vector<Gap> read_gaps(const std::filesystem::path& p) {
  std::vector<Gap> out;
  std::istringstream in(read_file(p));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "topic,first_missing_step,last_missing_step,count,reason") << p;
  while (std::getline(in, line)) {
    const auto f = split(line);
    EXPECT_EQ(f.size(), 5u) << line;
    if (f.size() != 5) continue;
    out.push_back(Gap{f[0], f[4], std::stoull(f[1]), std::stoull(f[2]), std::stoull(f[3])});
  }
  return out;
}

/// The steps of 0..final missing from `steps`, as ranges.
inline std::vector<std::pair<std::uint64_t, std::uint64_t>> holes(const std::vector<std::uint64_t>& steps, std::uint64_t final_step) {
  std::vector<std::pair<std::uint64_t, std::uint64_t>> out;
  std::uint64_t expected = 0;
  for (auto s : steps) {
    if (s > expected) out.emplace_back(expected, s - 1);
    expected = s + 1;
  }
  if (expected <= final_step) out.emplace_back(expected, final_step);
  return out;
}

}  // namespace ecoflight::test_support
