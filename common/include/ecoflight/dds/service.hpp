// The skeleton every co-simulation service's main() shares: CLI (--config, --help, --version),
// config loading, logging, signal handling, DDS participant, heartbeat, and the mapping of
// failures to exit codes (ecoflight/exit_codes.hpp). A service supplies only its body.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <optional>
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
/// std::invalid_argument -> kConfig, DdsError -> kDds, anything else -> kFailure. `discovery`, when
/// given, hears what DDS discovery finds (the Foxglove bridge follows the topics on the domain).
int run_service(const std::string& service, const std::string& description, int argc, char** argv,
                const std::function<void(CLI::App&)>& add_options, const std::function<int(ServiceContext&)>& body,
                eprosima::fastdds::dds::DomainParticipantListener* discovery = nullptr);

/// The start of a DDS command-line tool (ecoflight-status, -topics, -echo): adds -c/--config and
/// --version to `app`, parses argv, loads the config (the defaults without --config) and resolves
/// the DDS settings with the environment. Returns the exit code to stop with (0 after --help, 2
/// for bad flags, 3 for a bad config or environment value, with one line naming `tool`), or
/// nothing to go on.
struct ToolSetup {
  Config config;
  Settings settings;
};
std::optional<int> setup_tool(CLI::App& app, const std::string& tool, int argc, char** argv, ToolSetup& out);

/// Blocks until a shutdown is requested or `done()` returns true, checking every `poll_s`.
void wait_until(const std::function<bool()>& done, double poll_s = 0.05);

}  // namespace ecoflight::dds
