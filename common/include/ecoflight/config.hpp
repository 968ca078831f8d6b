// The one configuration schema every ecoflight process reads.
//
// A config file is YAML. Every key has a type, a unit, a valid range and (except `version`) a
// default, so a file only needs to list what differs from the paper. Unknown keys, missing
// required keys, wrong types and out-of-range values are `ConfigError`s naming the key.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "ecoflight/cosim_config.hpp"
#include "ecoflight/mission_config.hpp"
#include "ecoflight/optimizer_config.hpp"
#include "ecoflight/params.hpp"

namespace ecoflight {

/// Everything that can be configured. Later sections (time, DDS, services) join here so that the
/// whole system keeps one schema.
struct Config {
  int version = 1;  // schema version; required in files
  Params params;
  CosimConfig cosim;          // co-simulation sections (sim, dds, plant, monitor, regulator)
  OptimizerConfig optimizer;  // trajectory optimizer section
  MissionConfig mission;      // the delivery flight (mission service)
};

class ConfigError : public std::runtime_error {
 public:
  /// what() reads "<origin>: config key '<key>': <message>" (parts omitted when empty).
  ConfigError(std::string key, std::string message, std::string origin = "");
  /// Dotted key the error is about ("drone.body.mass_kg"), empty for file-level errors.
  const std::string& key() const noexcept { return key_; }
  const std::string& message() const noexcept { return message_; }
  /// The file (or string origin) it is about; empty until the loader names it.
  const std::string& origin() const noexcept { return origin_; }

 private:
  std::string key_;
  std::string message_;
  std::string origin_;
};

/// One schema entry, for documentation and `--print-config` style tools.
struct KeyInfo {
  std::string key;            // dotted path
  std::string unit;           // SI unit or "-" for dimensionless
  std::string description;
  std::string default_value;  // as YAML text; empty when required
  std::string range;          // human-readable valid range
  bool required = false;
};

Config default_config();
/// Parses YAML text. `origin` names the source in error messages.
Config load_config_string(const std::string& yaml_text, const std::string& origin = "<string>");
/// Reads and parses a file; a missing or unreadable file is a ConfigError too. A top-level
/// `base: FILE` (relative to this file's directory) is read first and this file's keys override
/// its (a scenario as the few keys it changes; bases nest up to 8 deep).
Config load_config_file(const std::string& path);
/// The whole configuration as YAML (every key, current values), loadable by `load_config_string`.
std::string dump_config(const Config& config);
/// Checks every value against the schema's ranges (useful after programmatic edits).
void validate(const Config& config);
std::vector<KeyInfo> describe_schema();

}  // namespace ecoflight
