// Test support: small text helpers of the multi-process tests (log tails, config edits, grep).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace ecoflight::test_support {

/// The last `n` characters of a log (for failure messages).
inline std::string tail(const std::string& s, std::size_t n = 3000) { return s.size() <= n ? s : "..." + s.substr(s.size() - n); }

/// `key: ...` (the rest of every such line) -> `key: value`, like re.sub(r"key: .*", ...).
inline std::string set_yaml(const std::string& text, const std::string& key, const std::string& value) {
  return std::regex_replace(text, std::regex(key + ": .*"), key + ": " + value);
}

/// Adds `key: value` as the first entry of the `sim:` section (a new section when there is none).
inline std::string add_sim(const std::string& text, const std::string& key, const std::string& value) {
  const auto pos = text.find("sim:\n");
  if (pos == std::string::npos) return text + "\nsim:\n  " + key + ": " + value + "\n";
  return text.substr(0, pos) + "sim:\n  " + key + ": " + value + "\n" + text.substr(pos + 5);
}

/// The lines of `text` that contain `needle`.
inline std::vector<std::string> lines_with(const std::string& text, const std::string& needle) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);)
    if (l.find(needle) != std::string::npos) out.push_back(l);
  return out;
}

/// A two-column `key,value` CSV with a header (the mission's summary.csv) as a map.
inline std::map<std::string, std::string> read_summary(const std::filesystem::path& p) {
  std::map<std::string, std::string> m;
  std::ifstream f(p);
  std::string line;
  std::getline(f, line);  // header
  while (std::getline(f, line)) {
    const auto c = line.find(',');
    if (c != std::string::npos) m[line.substr(0, c)] = line.substr(c + 1);
  }
  return m;
}

/// The first column (step) of every data row of a recorder CSV.
inline std::vector<std::uint64_t> steps_of(const std::filesystem::path& p) {
  std::vector<std::uint64_t> v;
  std::ifstream f(p);
  std::string line;
  std::getline(f, line);
  while (std::getline(f, line))
    if (!line.empty()) v.push_back(std::stoull(line.substr(0, line.find(','))));
  return v;
}

}  // namespace ecoflight::test_support
