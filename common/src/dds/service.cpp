#include "ecoflight/dds/service.hpp"

#include <spdlog/spdlog.h>
#include <sys/resource.h>

#include <chrono>
#include <iostream>
#include <thread>

#include "ecoflight/exit_codes.hpp"

namespace ecoflight::dds {

std::optional<int> setup_tool(CLI::App& app, const std::string& tool, int argc, char** argv, ToolSetup& out) {
  app.set_version_flag("--version", tool + " " + ECOFLIGHT_VERSION);
  std::string config_path;
  app.add_option("-c,--config", config_path, "ecoflight YAML config (dds.* for the domain, topic prefix and vehicle)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? exit_code::kOk : exit_code::kUsage;
  }
  try {
    out.config = config_path.empty() ? default_config() : load_config_file(config_path);
    out.settings = resolve_settings(out.config.cosim.dds);
  } catch (const std::exception& e) {  // ConfigError, DdsError (a bad environment value)
    std::cerr << tool << ": " << e.what() << "\n";
    return exit_code::kConfig;
  }
  return std::nullopt;
}

int run_service(const std::string& service, const std::string& description, int argc, char** argv,
                const std::function<void(CLI::App&)>& add_options, const std::function<int(ServiceContext&)>& body,
                eprosima::fastdds::dds::DomainParticipantListener* discovery) {
  CLI::App app{description};
  app.set_version_flag("--version", "ecoflight-" + service + " " + ECOFLIGHT_VERSION);
  std::string config_path;
  app.add_option("-c,--config", config_path, "YAML config file (default: built-in defaults)");
  if (add_options) add_options(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? exit_code::kOk : exit_code::kUsage;
  }

  Config config;
  try {
    config = config_path.empty() ? default_config() : load_config_file(config_path);
  } catch (const ConfigError& e) {
    std::cerr << "ecoflight-" << service << ": " << e.what() << "\n";
    return exit_code::kConfig;
  }
  Settings settings;
  std::string settings_error;
  try {
    settings = resolve_settings(config.cosim.dds);
  } catch (const DdsError& e) {  // a malformed ECOFLIGHT_* environment override is a config error
    settings_error = e.what();
  }
  setup_logging(service, settings_error.empty() ? settings.log_level : config.cosim.dds.log_level);
  install_signal_handlers();
  if (!settings_error.empty()) {
    spdlog::error("config: {}", settings_error);
    return exit_code::kConfig;
  }
  try {
    Participant participant(settings, "ecoflight-" + service, discovery);
    spdlog::info("starting: domain {}, vehicle {}, topic prefix '{}', time mode {}, config {}", settings.domain_id,
                 settings.vehicle_id, settings.topic_prefix, config.cosim.sim.time_mode,
                 config_path.empty() ? std::string("<defaults>") : config_path);
    Heartbeat heartbeat(participant, service, config.cosim.dds.heartbeat_period_s);
    ServiceContext ctx{config, participant, heartbeat};
    int code = exit_code::kFailure;
    std::string detail;
    try {
      code = body(ctx);
    } catch (const ConfigError& e) {
      spdlog::error("config: {}", e.what());
      code = exit_code::kConfig;
      detail = e.what();
    } catch (const std::invalid_argument& e) {
      spdlog::error("invalid configuration: {}", e.what());
      code = exit_code::kConfig;
      detail = e.what();
    } catch (const DdsError& e) {
      spdlog::error("DDS: {}", e.what());
      code = exit_code::kDds;
      detail = e.what();
    } catch (const std::exception& e) {
      spdlog::error("{}", e.what());
      code = exit_code::kFailure;
      detail = e.what();
    }
    using S = Heartbeat::State;
    const S final_state = code != exit_code::kOk ? S::Error : (received_signal() ? S::Stopped : S::Finished);
    if (received_signal()) spdlog::info("signal {} received, shutting down", received_signal());
    heartbeat.finish(final_state, detail.empty() ? "exit code " + std::to_string(code) : detail, code);
    participant.close();
    // Peak resident set of the whole process (issue 11: <= 64 MB per service), kernel's ru_maxrss in KiB.
    rusage ru{};
    ::getrusage(RUSAGE_SELF, &ru);
    auto seconds = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
    spdlog::info("stopped with exit code {}; peak RSS {:.1f} MB; CPU {:.2f} s user, {:.2f} s system", code,
                 static_cast<double>(ru.ru_maxrss) / 1024.0, seconds(ru.ru_utime), seconds(ru.ru_stime));
    return code;
  } catch (const ConfigError& e) {
    spdlog::error("config: {}", e.what());
    return exit_code::kConfig;
  } catch (const DdsError& e) {
    spdlog::error("DDS: {}", e.what());
    return exit_code::kDds;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return exit_code::kFailure;
  }
}

void wait_until(const std::function<bool()>& done, double poll_s) {
  const auto period = std::chrono::duration<double>(poll_s);
  while (!shutdown_requested() && !done()) std::this_thread::sleep_for(period);
}

}  // namespace ecoflight::dds
