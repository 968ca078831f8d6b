// Internal: the machinery that config sections use to register their keys.
// Each area (physics, co-simulation, optimizer, ...) has one `add_<area>(SchemaBuilder&)` in its
// own config_<area>.cpp and is listed once in config.cpp's schema().
#pragma once

#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <functional>
#include <initializer_list>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "ecoflight/config.hpp"

namespace ecoflight::schema {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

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

/// Upper bound of every key in seconds without a tighter one (about 31.7 years): the services turn
/// times into integer nanoseconds (std::int64_t, at most 9.2e18), so 1e300 s must not get through.
inline constexpr double kMaxSeconds = 1e9;
/// At most this many simulation steps in any derived count (sim.duration_s / sim.step_ns, a rate's
/// period / sim.step_ns): k * step_ns then stays below 1e18 ns for every allowed step.
inline constexpr double kMaxSteps = 1e9;

inline constexpr Range positive{0.0, kInf, true, false};
inline constexpr Range non_negative{0.0, kInf, false, false};
inline constexpr Range fraction{0.0, 1.0, true, false};  // (0, 1]

struct Field {
  KeyInfo info;
  std::function<void(Config&, const YAML::Node&)> read;   // throws ConfigError
  std::function<std::string(const Config&)> write;        // YAML scalar text
  std::function<void(const Config&)> check;               // throws ConfigError
};

/// Shortest text that reads back to exactly `v` (C++17 to_chars), e.g. "540000", "4.9e-06".
/// "[lo, hi]" (via a stream: GCC 12 -O3 warns falsely (-Wrestrict) on the operator+ chain).
inline std::string int_range_text(long lo, long hi) {
  std::ostringstream s;
  s << '[' << lo << ", " << hi << ']';
  return s.str();
}

inline std::string format_double(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

/// A YAML double-quoted scalar that loads back to `v` byte for byte: quotes and backslashes are
/// escaped, and control characters become \xNN. Bytes >= 0x80 pass through as they are (yaml-cpp
/// keeps them; a \xNN escape would load as the UTF-8 of U+00NN). The fuzzer found that the old
/// bare "..." dump of `a"b` did not load.
inline std::string yaml_quoted(const std::string& v) {
  static const char* hex = "0123456789ABCDEF";
  std::string out = "\"";
  for (const char ch : v) {
    const auto b = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (b < 0x20 || b == 0x7F) {
      out += "\\x";
      out += hex[b >> 4];
      out += hex[b & 0xF];
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

class SchemaBuilder {
 public:
  template <class Accessor>
  void number(std::string key, Accessor acc, Range range, std::string unit, std::string description) {
    if (unit == "s" && range.hi > kMaxSeconds) range.hi = kMaxSeconds, range.open_hi = false;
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
                     int_range_text(lo, hi), required};
    f.check = [key, acc, lo, hi](const Config& c) {
      const long v = acc(const_cast<Config&>(c));
      if (v < lo || v > hi)
        throw ConfigError(key, "value " + std::to_string(v) + " is outside " + int_range_text(lo, hi));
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

  /// A string restricted to `choices` (e.g. the downwash method).
  template <class Accessor>
  void choice(std::string key, Accessor acc, std::vector<std::string> choices, std::string description) {
    std::string listed;
    for (const auto& ch : choices) listed += (listed.empty() ? "" : ", ") + ch;
    Field f;
    f.info = KeyInfo{key, "-", std::move(description), acc(defaults_), "one of " + listed, false};
    f.check = [key, acc, choices, listed](const Config& c) {
      const std::string& v = acc(const_cast<Config&>(c));
      for (const auto& ch : choices)
        if (v == ch) return;
      throw ConfigError(key, "value '" + v + "' is not one of " + listed);
    };
    f.read = [acc, check = f.check](Config& c, const YAML::Node& n) {
      acc(c) = n.Scalar();
      check(c);
    };
    f.write = [acc](const Config& c) { return acc(const_cast<Config&>(c)); };
    add(std::move(f));
  }

  /// Free text (names, paths, prefixes). An empty default is allowed.
  template <class Accessor>
  void text(std::string key, Accessor acc, std::string description) {
    Field f;
    f.info = KeyInfo{key, "-", std::move(description), yaml_quoted(acc(defaults_)), "any string", false};
    f.check = [](const Config&) {};
    f.read = [acc](Config& c, const YAML::Node& n) { acc(c) = n.Scalar(); };
    f.write = [acc](const Config& c) { return yaml_quoted(acc(const_cast<Config&>(c))); };
    add(std::move(f));
  }

  template <class Accessor>
  void boolean(std::string key, Accessor acc, std::string description) {
    Field f;
    f.info = KeyInfo{key, "-", std::move(description), acc(defaults_) ? "true" : "false", "true or false", false};
    f.check = [](const Config&) {};
    f.read = [key, acc](Config& c, const YAML::Node& n) {
      try {
        acc(c) = n.as<bool>();
      } catch (const YAML::Exception&) {
        throw ConfigError(key, "expected true or false, got '" + n.Scalar() + "'");
      }
    };
    f.write = [acc](const Config& c) { return acc(const_cast<Config&>(c)) ? std::string("true") : std::string("false"); };
    add(std::move(f));
  }

  std::vector<Field> take() { return std::move(fields_); }

 private:
  void add(Field f) { fields_.push_back(std::move(f)); }
  Config defaults_{};
  std::vector<Field> fields_;
};

/// Accessor lambda for a Config member path: EF_FIELD(params.drone.arm_length_m).
#define EF_FIELD(path) [](::ecoflight::Config& c) -> auto& { return c.path; }

void add_physics(SchemaBuilder& b);
void add_cosim(SchemaBuilder& b);
void add_optimizer(SchemaBuilder& b);
void add_mission(SchemaBuilder& b);

}  // namespace ecoflight::schema
