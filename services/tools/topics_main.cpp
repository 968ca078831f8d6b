// ecoflight-topics: the ecoflight topics on the domain, from DDS discovery (like `ros2 topic list
// -v`): each topic with its type and the writers and readers that announce it, by participant
// name, with the QoS each announces. Nothing comes from a table in the code: a topic is listed
// when some endpoint (ours or another vendor's) announces it.
//
//   ecoflight-topics                  # listen --timeout s (default 5), print, exit
//   ecoflight-topics -v               # ... with every endpoint and its QoS
//   ecoflight-topics --format json    # one JSON object per topic
//   ecoflight-topics --watch          # then print every change as it happens, until Ctrl-C
//
// Exit 0 when at least one ecoflight topic was seen, 5 (kNothingSeen) when none within --timeout.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <string>
#include <thread>

#include "discovery.hpp"
#include "ecoflight/config.hpp"
#include "ecoflight/dds/service.hpp"
#include "ecoflight/dds/participant.hpp"
#include "ecoflight/dds/runtime.hpp"
#include "ecoflight/exit_codes.hpp"
#include "graph.hpp"

namespace {
using namespace ecoflight;
namespace edds = ::ecoflight::dds;
using Clock = std::chrono::steady_clock;

std::string json_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o;
}

void print_table(const tools::Graph& g, const std::vector<tools::TopicInfo>& topics, bool verbose) {
  for (const auto& t : topics) {
    std::string types;
    for (const auto& ty : t.types) types += (types.empty() ? "" : " | ") + ty;
    std::printf("%s [%s]  %zu writer%s, %zu reader%s\n", t.name.c_str(), types.c_str(), t.writers.size(), t.writers.size() == 1 ? "" : "s",
                t.readers.size(), t.readers.size() == 1 ? "" : "s");
    if (!verbose) continue;
    for (const auto* list : {&t.writers, &t.readers})
      for (const auto* e : *list)
        std::printf("    %s %-28s %s%s%s\n", e->is_writer ? "writer" : "reader", g.participant_name(e->participant_guid).c_str(),
                    tools::describe(e->qos).c_str(), e->type_information ? ", type information" : "",
                    t.types.size() > 1 ? (" [" + e->type + "]").c_str() : "");
  }
}

void print_json(const tools::Graph& g, const std::vector<tools::TopicInfo>& topics) {
  for (const auto& t : topics) {
    std::string out = "{\"topic\":\"" + json_escape(t.name) + "\",\"types\":[";
    for (std::size_t i = 0; i < t.types.size(); ++i) out += (i ? ",\"" : "\"") + json_escape(t.types[i]) + "\"";
    out += "]";
    for (const auto* list : {&t.writers, &t.readers}) {
      out += list == &t.writers ? ",\"writers\":[" : ",\"readers\":[";
      bool first = true;
      for (const auto* e : *list) {
        out += std::string(first ? "" : ",") + "{\"participant\":\"" + json_escape(g.participant_name(e->participant_guid)) +
               "\",\"type\":\"" + json_escape(e->type) + "\",\"reliable\":" + (e->qos.reliable ? "true" : "false") +
               ",\"transient_local\":" + (e->qos.transient_local ? "true" : "false") +
               ",\"type_information\":" + (e->type_information ? "true" : "false") + "}";
        first = false;
      }
      out += "]";
    }
    std::printf("%s}\n", out.c_str());
  }
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"List the ecoflight topics on the DDS domain, with their types, writers, readers and QoS (from discovery)."};
  std::string format = "text";
  // Discovery of a running system can wait for each participant's next announcement (Fast DDS'
  // period is 3 s; measured 0.23-3.5 s to the first sample of a running cruise): listen longer.
  double timeout_s = 5.0;
  bool verbose = false, watch = false, any_prefix = false;
  app.add_option("--timeout", timeout_s, "Seconds to listen to discovery before printing")->check(CLI::PositiveNumber);
  app.add_flag("-v,--verbose", verbose, "Every writer and reader, by participant name, with its QoS");
  app.add_option("--format", format, "text or json (one object per topic)")->check(CLI::IsMember({"text", "json"}));
  app.add_flag("--watch", watch, "After the list, print every discovery change (+ new, - gone, ~ QoS changed) until Ctrl-C");
  app.add_flag("--any-prefix", any_prefix, "Topics of every topic prefix (default: dds.topic_prefix / ECOFLIGHT_TOPIC_PREFIX only)");
  edds::ToolSetup setup;
  if (const auto stop = edds::setup_tool(app, "ecoflight-topics", argc, argv, setup)) return *stop;
  const edds::Settings& settings = setup.settings;
  edds::install_signal_handlers();
  std::string own;
  bool listed = false;
  std::mutex out_m;
  tools::DiscoveryListener listener([&](const tools::GraphEvent& ev) {
    std::lock_guard l(out_m);
    if (!watch || !listed) return;
    if (ev.is_participant) {
      std::printf("%c participant %s\n", ev.what, ev.participant_name.c_str());
    } else {
      const auto& e = ev.endpoint;
      if (e.participant_guid == own || !tools::is_ecoflight_topic(e.topic, settings.topic_prefix, any_prefix)) return;
      std::printf("%c %s %s [%s] %s (%s)\n", ev.what, e.is_writer ? "writer" : "reader", e.topic.c_str(), e.type.c_str(),
                  ev.participant_name.c_str(), tools::describe(e.qos).c_str());
    }
    std::fflush(stdout);
  });
  try {
    edds::Participant participant(settings, "ecoflight-topics", &listener);
    own = tools::DiscoveryListener::text(participant.raw()->guid().guidPrefix);
    const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
    while (Clock::now() < until && !edds::shutdown_requested()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const bool any = listener.with_graph([&](const tools::Graph& g) {
      const auto topics = g.topics(settings.topic_prefix, any_prefix, own);
      std::lock_guard l(out_m);
      if (format == "json") print_json(g, topics);
      else print_table(g, topics, verbose);
      std::fflush(stdout);
      listed = true;
      return !topics.empty();
    });
    if (!any && !watch) {
      std::fprintf(stderr, "ecoflight-topics: no ecoflight topic%s on domain %d within %g s\n",
                   any_prefix ? "" : (" with prefix '" + settings.topic_prefix + "'").c_str(), settings.domain_id, timeout_s);
      return exit_code::kNothingSeen;
    }
    if (watch)
      while (!edds::shutdown_requested()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    participant.close();
    return any || watch ? exit_code::kOk : exit_code::kNothingSeen;
  } catch (const std::exception& e) {
    std::cerr << "ecoflight-topics: " << e.what() << "\n";
    return exit_code::kDds;
  }
}
