// Fuzz target: the YAML config loader, every section of the one schema (physics, sim, dds, plant,
// monitor, regulator, optimizer, mission) through load_config_string.
// Invariants: bad text is a ConfigError (never another exception, never a crash) whose message
// names the origin; accepted text validates, and its dump loads back to the same dump.
#include <string>

#include "ecoflight/config.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ecoflight;
  const std::string text(reinterpret_cast<const char*>(data), size);
  Config c;
  try {
    c = load_config_string(text, "<fuzz>");
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    FUZZ_CHECK(what.rfind("<fuzz>", 0) == 0, "a config error that does not name its origin: '%s'", what.c_str());
    FUZZ_CHECK(!e.message().empty(), "a config error without a message: '%s'", what.c_str());
    return 0;
  } catch (const std::exception& e) {
    FUZZ_CHECK(false, "load_config_string threw a non-ConfigError: %s", e.what());
  }
  try {
    validate(c);
  } catch (const std::exception& e) {
    FUZZ_CHECK(false, "an accepted config fails validate(): %s", e.what());
  }
  const std::string dumped = dump_config(c);
  std::string again;
  try {
    again = dump_config(load_config_string(dumped, "<dump>"));
  } catch (const std::exception& e) {
    FUZZ_CHECK(false, "the dump of an accepted config does not load: %s", e.what());
  }
  FUZZ_CHECK(again == dumped, "dump -> load -> dump changed the config");
  return 0;
}
