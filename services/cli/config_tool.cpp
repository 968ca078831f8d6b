// ecoflight-config: print the defaults, check a file, or list the schema.
#include <CLI/CLI.hpp>

#include <iostream>

#include "ecoflight/config.hpp"
#include "ecoflight/exit_codes.hpp"

int main(int argc, char** argv) {
  using namespace ecoflight;
  CLI::App app{"Inspect ecoflight's configuration schema."};
  app.set_version_flag("--version", std::string("ecoflight-config ") + ECOFLIGHT_VERSION);
  app.require_subcommand(1);
  std::string file;
  auto* dump = app.add_subcommand("dump", "Print every key with its value (defaults, or FILE's values) as YAML");
  dump->add_option("file", file, "Config file to load first");
  auto* check = app.add_subcommand("check", "Validate a config file; exit 3 with the offending key on error");
  check->add_option("file", file, "Config file")->required();
  auto* schema = app.add_subcommand("schema", "Print the schema as a Markdown table");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? exit_code::kOk : exit_code::kUsage;
  }
  try {
    if (*dump) std::cout << dump_config(file.empty() ? default_config() : load_config_file(file));
    if (*check) {
      load_config_file(file);
      std::cout << file << ": ok\n";
    }
    if (*schema) {
      std::cout << "| key | unit | default | valid range | description |\n|---|---|---|---|---|\n";
      for (const KeyInfo& k : describe_schema())
        std::cout << "| `" << k.key << "` | " << k.unit << " | " << (k.required ? "required" : k.default_value) << " | " << k.range
                  << " | " << k.description << " |\n";
    }
  } catch (const ConfigError& e) {
    std::cerr << "ecoflight-config: " << e.what() << "\n";
    return exit_code::kConfig;
  }
  return exit_code::kOk;
}
