// The skeleton every co-simulation service's main() shares: CLI (--config, --help, --version),
// config loading, logging, signal handling, DDS participant, heartbeat, and the mapping of
// failures to exit codes (ecoflight/exit_codes.hpp). A service supplies only its body.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>

#include "ecoflight/config.hpp"
#include "ecoflight/dds/participant.hpp"
#include "ecoflight/dds/runtime.hpp"

namespace ecoflight::dds {

struct ServiceContext {
  const Config& config;
  Participant& participant;
  Heartbeat& heartbeat;
};

/// Runs `body` and returns the process exit code. `add_options` may add service-specific flags.
/// Exceptions escaping the body become one log line and an exit code: ConfigError and
/// std::invalid_argument -> kConfig, DdsError -> kDds, anything else -> kFailure.
int run_service(const std::string& service, const std::string& description, int argc, char** argv,
                const std::function<void(CLI::App&)>& add_options, const std::function<int(ServiceContext&)>& body);

/// Blocks until a shutdown is requested or `done()` returns true, checking every `poll_s`.
void wait_until(const std::function<bool()>& done, double poll_s = 0.05);

}  // namespace ecoflight::dds
