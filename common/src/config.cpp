#include "ecoflight/config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "schema.hpp"

namespace ecoflight {

namespace {
std::string compose(const std::string& key, const std::string& message, const std::string& origin) {
  std::string text = origin.empty() ? "" : origin + ": ";
  if (!key.empty()) text += "config key '" + key + "': ";
  return text + message;
}
}  // namespace

ConfigError::ConfigError(std::string key, std::string message, std::string origin)
    : std::runtime_error(compose(key, message, origin)), key_(std::move(key)), message_(std::move(message)), origin_(std::move(origin)) {}

namespace {

using namespace schema;

const std::vector<Field>& all_fields() {
  static const std::vector<Field> fields = [] {
    SchemaBuilder b;
    b.integer("version", [](Config& c) -> int& { return c.version; }, 1, 1, "-", "Config schema version", true);
    add_physics(b);
    add_cosim(b);
    add_optimizer(b);
    add_mission(b);
    return b.take();
  }();
  return fields;
}

const std::map<std::string, const Field*>& index() {
  static const std::map<std::string, const Field*> map = [] {
    std::map<std::string, const Field*> m;
    for (const auto& f : all_fields()) m.emplace(f.info.key, &f);
    return m;
  }();
  return map;
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string suggestion(const std::string& key) {
  std::string best;
  std::size_t best_d = 4;  // suggest only close matches
  for (const auto& f : all_fields()) {
    const std::size_t d = edit_distance(key, f.info.key);
    if (d < best_d) best_d = d, best = f.info.key;
  }
  return best.empty() ? "" : " (did you mean '" + best + "'?)";
}

bool is_prefix_of_some_key(const std::string& prefix) {
  const auto& m = index();
  auto it = m.lower_bound(prefix + ".");
  return it != m.end() && it->first.compare(0, prefix.size() + 1, prefix + ".") == 0;
}

/// 1-based line of a node in the YAML text, 0 when yaml-cpp does not know it.
int line_of(const YAML::Node& n) { return n.Mark().line + 1; }

/// yaml-cpp 0.7 keeps every pair of a mapping, a repeated key included (then the last one won):
/// a repeated key is an error naming its path and both lines.
void reject_duplicate_keys(const YAML::Node& map, const std::string& path) {
  std::map<std::string, int> first_line;
  for (const auto& kv : map) {
    if (!kv.first.IsScalar()) throw ConfigError(path, "a key must be a plain name (line " + std::to_string(line_of(kv.first)) + ")");
    const std::string name = kv.first.Scalar();
    const auto [it, fresh] = first_line.emplace(name, line_of(kv.first));
    if (!fresh)
      throw ConfigError(path.empty() ? name : path + "." + name, "duplicate key (line " + std::to_string(line_of(kv.first)) +
                                                                    ", first at line " + std::to_string(it->second) + ")");
  }
}

void read_node(Config& c, const YAML::Node& node, const std::string& path, std::vector<std::string>& seen) {
  if (node.IsMap()) {
    if (!path.empty() && index().count(path)) throw ConfigError(path, "expected a value, got a mapping");
    if (!path.empty() && !is_prefix_of_some_key(path)) throw ConfigError(path, "unknown key" + suggestion(path));
    reject_duplicate_keys(node, path);
    for (const auto& kv : node) {
      const std::string name = kv.first.Scalar();
      read_node(c, kv.second, path.empty() ? name : path + "." + name, seen);
    }
    return;
  }
  auto it = index().find(path);
  if (it == index().end()) {
    if (is_prefix_of_some_key(path)) throw ConfigError(path, "expected a mapping of sub-keys");
    throw ConfigError(path, "unknown key" + suggestion(path));
  }
  if (!node.IsScalar()) throw ConfigError(path, "expected a scalar value");
  it->second->read(c, node);
  seen.push_back(path);
}

}  // namespace

Config default_config() { return Config{}; }

namespace {

constexpr int kMaxBaseDepth = 8;

std::string slurp_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError("", "cannot open config file '" + path + "'");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

/// Reads `yaml_text` on top of `c`. A top-level `base: FILE` (relative to `dir`, the directory of
/// the file being read) is read first, so this file's keys override the base's.
void read_layer(Config& c, const std::string& yaml_text, const std::string& origin, const std::filesystem::path& dir,
                std::vector<std::string>& seen, int depth) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ConfigError("", std::string("YAML syntax error: ") + e.what(), origin);
  }
  if (!root.IsMap()) throw ConfigError("", "the top level must be a mapping", origin);
  try {
    reject_duplicate_keys(root, "");
    const YAML::Node& const_root = root;  // const: looking up "base" must not add it
    if (const YAML::Node b = const_root["base"]) {
      if (!b.IsScalar() || b.Scalar().empty()) throw ConfigError("base", "expected the path of a config file");
      if (depth >= kMaxBaseDepth) throw ConfigError("base", "more than " + std::to_string(kMaxBaseDepth) + " nested bases (a cycle?)");
      const std::filesystem::path base = dir / b.Scalar();
      read_layer(c, slurp_config(base.string()), base.string(), base.parent_path(), seen, depth + 1);
      root.remove("base");
    }
    read_node(c, root, "", seen);
  } catch (const ConfigError& e) {
    if (!e.origin().empty()) throw;
    throw ConfigError(e.key(), e.message(), origin);
  }
}

Config finish(Config c, const std::vector<std::string>& seen, const std::string& origin) {
  try {
    for (const auto& f : all_fields()) {
      if (f.info.required && std::find(seen.begin(), seen.end(), f.info.key) == seen.end())
        throw ConfigError(f.info.key, "required key is missing");
    }
    validate(c);
  } catch (const ConfigError& e) {
    throw ConfigError(e.key(), e.message(), origin);
  }
  return c;
}

}  // namespace

Config load_config_string(const std::string& yaml_text, const std::string& origin) {
  Config c = default_config();
  std::vector<std::string> seen;
  read_layer(c, yaml_text, origin, std::filesystem::current_path(), seen, 0);
  return finish(c, seen, origin);
}

Config load_config_file(const std::string& path) {
  const std::string text = slurp_config(path);
  Config c = default_config();
  std::vector<std::string> seen;
  read_layer(c, text, path, std::filesystem::path(path).parent_path(), seen, 0);
  return finish(c, seen, path);
}

namespace {

/// A count of simulation steps derived from `seconds` must stay within kMaxSteps; `what` names the
/// value in the message ("value 1e+08 s", "its period ...").
void check_steps(const std::string& key, double seconds, long step_ns, const std::string& what) {
  const double steps = seconds * 1e9 / static_cast<double>(step_ns);
  if (steps > kMaxSteps)
    throw ConfigError(key, what + " is " + format_double(steps) + " steps of sim.step_ns = " + std::to_string(step_ns) +
                               " ns; at most " + std::to_string(static_cast<long long>(kMaxSteps)) + " steps (sim time is integer nanoseconds)");
}

void check_rate(const std::string& key, double rate_hz, long step_ns) {
  check_steps(key, 1.0 / rate_hz, step_ns, "its period " + format_double(1.0 / rate_hz) + " s");
}

/// Limits that involve more than one key (each key's own range is checked first).
void check_derived(const Config& c) {
  const auto& sim = c.cosim.sim;
  check_steps("sim.duration_s", sim.duration_s, sim.step_ns, "value " + format_double(sim.duration_s) + " s");
  check_rate("plant.controller_rate_hz", c.cosim.plant.controller_rate_hz, sim.step_ns);
  check_rate("cruise_regulator.rate_hz", c.cosim.cruise_regulator.rate_hz, sim.step_ns);
  check_rate("mission.rate_hz", c.mission.rate_hz, sim.step_ns);
  if (sim.recorder_wait_period_steps > 1 && !sim.plant_state_reliable)
    throw ConfigError("sim.recorder_wait_period_steps",
                      "value " + std::to_string(sim.recorder_wait_period_steps) +
                          " needs sim.plant_state_reliable: true (the recorder must read reliably the steps the plant does not wait for)");
  if (sim.recorder_wait_period_steps > 16)
    throw ConfigError("sim.recorder_wait_period_steps", "value " + std::to_string(sim.recorder_wait_period_steps) +
                                                            " exceeds 16: between two waits the plant and energy state writers must keep every state for the recorder, re-sends included (256 states, dds::kReliableStateDepth)");
  const double lead_sim_s = c.mission.realtime_plan_lead_s * sim.speed_factor;
  if (lead_sim_s > kMaxSeconds)
    throw ConfigError("mission.realtime_plan_lead_s", "value x sim.speed_factor = " + format_double(lead_sim_s) +
                                                          " s of sim time; at most " + format_double(kMaxSeconds) + " s");
}

}  // namespace

void validate(const Config& config) {
  for (const auto& f : all_fields()) f.check(config);
  check_derived(config);
}

std::string dump_config(const Config& config) {
  // Emit nested YAML in schema order, one comment per key with unit and description.
  std::ostringstream out;
  out << "# ecoflight configuration (every key; values as loaded)\n";
  std::vector<std::string> open;  // currently open mapping path components
  for (const auto& f : all_fields()) {
    std::vector<std::string> parts;
    std::stringstream ss(f.info.key);
    for (std::string part; std::getline(ss, part, '.');) parts.push_back(part);
    std::size_t common = 0;
    while (common < open.size() && common + 1 < parts.size() && open[common] == parts[common]) ++common;
    open.resize(common);
    for (std::size_t i = common; i + 1 < parts.size(); ++i) {
      out << std::string(2 * i, ' ') << parts[i] << ":\n";
      open.push_back(parts[i]);
    }
    out << std::string(2 * (parts.size() - 1), ' ') << parts.back() << ": " << f.write(config) << "  # ["
        << f.info.unit << "] " << f.info.description << "\n";
  }
  return out.str();
}

std::vector<KeyInfo> describe_schema() {
  std::vector<KeyInfo> keys;
  for (const auto& f : all_fields()) keys.push_back(f.info);
  return keys;
}

}  // namespace ecoflight
