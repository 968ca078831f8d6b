#include "ecoflight/config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <sstream>

namespace ecoflight {

namespace {
std::string compose(const std::string& key, const std::string& message, const std::string& origin) {
  std::string text = origin.empty() ? "" : origin + ": ";
  if (!key.empty()) text += "config key '" + key + "': ";
  return text + message;
}
}  // namespace

ConfigError::ConfigError(std::string key, std::string message, std::string origin)
    : std::runtime_error(compose(key, message, origin)), key_(std::move(key)), message_(std::move(message)) {}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Valid interval of a numeric key. `open_lo` excludes the lower bound (strictly positive etc.).
struct Range {
  double lo = -kInf;
  double hi = kInf;
  bool open_lo = false;
  bool open_hi = false;

  bool contains(double v) const {
    if (open_lo ? !(v > lo) : !(v >= lo)) return false;
    if (open_hi ? !(v < hi) : !(v <= hi)) return false;
    return true;
  }
  std::string text() const {
    std::ostringstream s;
    s.precision(10);
    s << (open_lo ? "(" : "[");
    if (std::isinf(lo)) s << "-inf"; else s << lo;
    s << ", ";
    if (std::isinf(hi)) s << "inf"; else s << hi;
    s << (open_hi ? ")" : "]");
    return s.str();
  }
};

constexpr Range positive{0.0, kInf, true, false};
constexpr Range non_negative{0.0, kInf, false, false};
constexpr Range fraction{0.0, 1.0, true, false};  // (0, 1]

struct Field {
  KeyInfo info;
  std::function<void(Config&, const YAML::Node&)> read;   // throws ConfigError
  std::function<std::string(const Config&)> write;        // YAML scalar text
  std::function<void(const Config&)> check;               // throws ConfigError
};

/// Shortest text that reads back to exactly `v` (C++17 to_chars), e.g. "540000", "4.9e-06".
std::string format_double(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

class SchemaBuilder {
 public:
  template <class Accessor>
  void number(std::string key, Accessor acc, Range range, std::string unit, std::string description) {
    Field f;
    f.info = KeyInfo{key, std::move(unit), std::move(description), format_double(acc(defaults_)), range.text(), false};
    f.check = [key, acc, range](const Config& c) {
      const double v = acc(const_cast<Config&>(c));
      if (!std::isfinite(v)) throw ConfigError(key, "value must be finite");
      if (!range.contains(v)) throw ConfigError(key, "value " + format_double(v) + " is outside " + range.text());
    };
    f.read = [key, acc, check = f.check](Config& c, const YAML::Node& n) {
      double v = 0.0;
      try {
        v = n.as<double>();
      } catch (const YAML::Exception&) {
        throw ConfigError(key, "expected a number, got '" + (n.IsScalar() ? n.Scalar() : std::string("<non-scalar>")) + "'");
      }
      acc(c) = v;
      check(c);
    };
    f.write = [acc](const Config& c) { return format_double(acc(const_cast<Config&>(c))); };
    add(std::move(f));
  }

  template <class Accessor>
  void integer(std::string key, Accessor acc, long lo, long hi, std::string unit, std::string description, bool required = false) {
    Field f;
    f.info = KeyInfo{key, std::move(unit), std::move(description), required ? "" : std::to_string(acc(defaults_)),
                     "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]", required};
    f.check = [key, acc, lo, hi](const Config& c) {
      const long v = acc(const_cast<Config&>(c));
      if (v < lo || v > hi)
        throw ConfigError(key, "value " + std::to_string(v) + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    };
    f.read = [key, acc, check = f.check](Config& c, const YAML::Node& n) {
      long v = 0;
      try {
        v = n.as<long>();
      } catch (const YAML::Exception&) {
        throw ConfigError(key, "expected an integer, got '" + (n.IsScalar() ? n.Scalar() : std::string("<non-scalar>")) + "'");
      }
      acc(c) = static_cast<std::remove_reference_t<decltype(acc(c))>>(v);
      check(c);
    };
    f.write = [acc](const Config& c) { return std::to_string(acc(const_cast<Config&>(c))); };
    add(std::move(f));
  }

  std::vector<Field> take() { return std::move(fields_); }

 private:
  void add(Field f) { fields_.push_back(std::move(f)); }
  Config defaults_{};
  std::vector<Field> fields_;
};

#define EF_FIELD(path) [](Config& c) -> auto& { return c.path; }

void add_physics(SchemaBuilder& b) {
  // Table 1
  b.number("environment.air_density_kgpm3", EF_FIELD(params.environment.air_density_kgpm3), positive, "kg/m^3", "Air density rho (Table 1)");
  b.number("environment.gravity_mps2", EF_FIELD(params.environment.gravity_mps2), positive, "m/s^2", "Gravitational acceleration g (Table 1)");
  b.number("energy.power_transfer_efficiency", EF_FIELD(params.energy.power_transfer_efficiency), fraction, "-", "Battery-to-propeller power transfer efficiency eta (Table 1)");
  b.number("energy.upscaling_factor", EF_FIELD(params.energy.upscaling_factor), positive, "-", "Induced-power up-scaling factor kappa (Table 1)");
  b.number("energy.avionics_power_W", EF_FIELD(params.energy.avionics_power_W), non_negative, "W", "Avionics power P_avio of eq. (2); not printed, 0 reproduces the paper");
  b.number("energy.charging_efficiency", EF_FIELD(params.energy.charging_efficiency), fraction, "-", "Battery charging efficiency eta_c of eq. (2); not printed");
  b.number("battery.specific_energy_Jpkg", EF_FIELD(params.battery.specific_energy_Jpkg), positive, "J/kg", "Battery specific energy S_batt (Table 1)");
  b.number("battery.safety_factor", EF_FIELD(params.battery.safety_factor), Range{1.0, kInf}, "-", "Battery safety factor f (Table 1)");
  b.number("battery.depth_of_discharge", EF_FIELD(params.battery.depth_of_discharge), fraction, "-", "Usable depth of discharge gamma (Table 1)");
  // Table 2
  b.integer("drone.rotors", EF_FIELD(params.drone.rotors), 4, 4, "-", "Number of rotors n (the 16-state model is a quadrotor)");
  b.integer("drone.blades_per_rotor", EF_FIELD(params.drone.blades_per_rotor), 1, 12, "-", "Blades per rotor N");
  b.number("drone.blade_root_offset_m", EF_FIELD(params.drone.blade_root_offset_m), non_negative, "m", "Offset between blade root and motor hub epsilon");
  b.number("drone.blade_mass_kg", EF_FIELD(params.drone.blade_mass_kg), non_negative, "kg", "Mass of one blade m_b (included in the body mass)");
  b.number("drone.propeller_radius_m", EF_FIELD(params.drone.propeller_radius_m), positive, "m", "Propeller radius r");
  b.number("drone.rotor_disk_area_m2", EF_FIELD(params.drone.rotor_disk_area_m2), positive, "m^2", "Spinning area of one rotor varsigma");
  b.number("drone.arm_length_m", EF_FIELD(params.drone.arm_length_m), positive, "m", "Distance rotor to centre of mass l");
  for (auto [name, label] : {std::pair{"body", "drone body (k=1)"}, std::pair{"battery", "battery (k=2)"}, std::pair{"payload", "payload (k=3)"}}) {
    const std::string n = name;
    auto section = [n](Config& c) -> Section& {
      return n == "body" ? c.params.drone.body : n == "battery" ? c.params.drone.battery : c.params.drone.payload;
    };
    b.number("drone." + n + ".mass_kg", [section](Config& c) -> double& { return section(c).mass_kg; },
             n == "body" ? positive : non_negative, "kg", std::string("Mass of the ") + label);
    b.number("drone." + n + ".drag_coefficient", [section](Config& c) -> double& { return section(c).drag_coefficient; },
             non_negative, "-", std::string("Drag coefficient of the ") + label);
    b.number("drone." + n + ".area_m2", [section](Config& c) -> double& { return section(c).area_m2; },
             non_negative, "m^2", std::string("Projected area of the ") + label);
  }
  b.number("drone.thrust_coefficient", EF_FIELD(params.drone.thrust_coefficient), positive, "-", "Propeller thrust coefficient C_T");
  b.number("drone.torque_coefficient", EF_FIELD(params.drone.torque_coefficient), positive, "-", "Propeller torque coefficient C_Q");
  b.number("drone.profile_power_factor", EF_FIELD(params.drone.profile_power_factor), non_negative, "(m/kg)^0.5", "Profile power factor kappa_2");
  b.number("drone.thrust_rotor_speed_factor", EF_FIELD(params.drone.thrust_rotor_speed_factor), non_negative, "(m/kg)^-0.5", "Thrust-rotor speed scaling factor kappa_3");
  b.number("drone.inertia_x_kgm2", EF_FIELD(params.drone.inertia_x_kgm2), positive, "kg m^2", "Body inertia I_x");
  b.number("drone.inertia_y_kgm2", EF_FIELD(params.drone.inertia_y_kgm2), positive, "kg m^2", "Body inertia I_y");
  b.number("drone.inertia_z_kgm2", EF_FIELD(params.drone.inertia_z_kgm2), positive, "kg m^2", "Body inertia I_z");
  b.number("motor.rotor_inertia_kgm2", EF_FIELD(params.motor.rotor_inertia_kgm2), non_negative, "kg m^2", "Motor moment of inertia J_m");
  b.number("motor.torque_constant_Vspr", EF_FIELD(params.motor.torque_constant_Vspr), positive, "V s/rad", "Motor torque constant K_T");
  b.number("motor.friction_torque_Nm", EF_FIELD(params.motor.friction_torque_Nm), non_negative, "N m", "Motor friction torque T_f");
  b.number("motor.winding_resistance_ohm", EF_FIELD(params.motor.winding_resistance_ohm), non_negative, "ohm", "Phase winding resistance R");
  b.number("motor.viscous_damping_Nmspr", EF_FIELD(params.motor.viscous_damping_Nmspr), non_negative, "N m s/rad", "Motor viscous damping D_f");
  b.number("motor.max_speed_radps", EF_FIELD(params.motor.max_speed_radps), positive, "rad/s", "Maximum motor angular velocity omega_max");
  b.number("landing.incentive_decay_rate_pm2", EF_FIELD(params.landing.incentive_decay_rate_pm2), positive, "1/m^2", "Landing-incentive decay rate k of eq. (17)");
}

#undef EF_FIELD

const std::vector<Field>& schema() {
  static const std::vector<Field> fields = [] {
    SchemaBuilder b;
    b.integer("version", [](Config& c) -> int& { return c.version; }, 1, 1, "-", "Config schema version", true);
    add_physics(b);
    return b.take();
  }();
  return fields;
}

const std::map<std::string, const Field*>& index() {
  static const std::map<std::string, const Field*> map = [] {
    std::map<std::string, const Field*> m;
    for (const auto& f : schema()) m.emplace(f.info.key, &f);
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
  for (const auto& f : schema()) {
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

void read_node(Config& c, const YAML::Node& node, const std::string& path, std::vector<std::string>& seen) {
  if (node.IsMap()) {
    if (!path.empty() && index().count(path)) throw ConfigError(path, "expected a value, got a mapping");
    if (!path.empty() && !is_prefix_of_some_key(path)) throw ConfigError(path, "unknown key" + suggestion(path));
    for (const auto& kv : node) {
      const std::string name = kv.first.as<std::string>();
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

Config load_config_string(const std::string& yaml_text, const std::string& origin) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ConfigError("", std::string("YAML syntax error: ") + e.what(), origin);
  }
  if (!root.IsMap()) throw ConfigError("", "the top level must be a mapping", origin);
  Config c = default_config();
  std::vector<std::string> seen;
  try {
    read_node(c, root, "", seen);
    for (const auto& f : schema()) {
      if (f.info.required && std::find(seen.begin(), seen.end(), f.info.key) == seen.end())
        throw ConfigError(f.info.key, "required key is missing");
    }
    validate(c);
  } catch (const ConfigError& e) {
    throw ConfigError(e.key(), e.message(), origin);
  }
  return c;
}

Config load_config_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError("", "cannot open config file '" + path + "'");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return load_config_string(buffer.str(), path);
}

void validate(const Config& config) {
  for (const auto& f : schema()) f.check(config);
}

std::string dump_config(const Config& config) {
  // Emit nested YAML in schema order, one comment per key with unit and description.
  std::ostringstream out;
  out << "# ecoflight configuration (every key; values as loaded)\n";
  std::vector<std::string> open;  // currently open mapping path components
  for (const auto& f : schema()) {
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
  for (const auto& f : schema()) keys.push_back(f.info);
  return keys;
}

}  // namespace ecoflight
