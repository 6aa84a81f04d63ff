#include "explainer/format.h"

#include <cstdio>
#include <sstream>

#include "google/protobuf/util/json_util.h"

namespace xgdrl::explainer {
namespace {

std::string Row(const proto::ResourceRow& row) {
  const proto::ResourceReport& r = row.report();
  char line[384];
  std::snprintf(line, sizeof(line),
                "%-10s %5u %8u %8.1f %10.1f %10.1f %10.1f %7u %16.3f  %s %s\n",
                r.role().c_str(), r.role_index(), r.pid(), r.cpu_percent(),
                r.rss_bytes() / 1048576.0, r.peak_rss_bytes() / 1048576.0,
                r.vms_bytes() / 1048576.0, r.threads(), row.unix_time_s(),
                r.host().empty() ? "-" : r.host().c_str(),
                row.peer().empty() ? "-" : row.peer().c_str());
  return line;
}

const char* kResourceHeader =
    "role       index      pid   cpu_%    rss_MiB   peak_MiB    vms_MiB "
    "threads      unix_time_s  host peer\n";

}  // namespace

std::string FormatExplanation(const proto::Explanation& e) {
  std::ostringstream out;
  out << e.text() << "\n\n";
  const bool success = e.actions_size() > 0 && e.actions(0).has_p_success();
  const bool calibrated =
      e.actions_size() > 0 && e.actions(0).calibrated_size();
  // The widest name of a 9-steer set, "right 0.25 + coast + brake", fits.
  out << "  #  action                          Q   P_learn"
      << (success ? "  P_success" : "") << "  P_intro_raw  "
      << "P_intro_rect  P_intro_norm"
      << (calibrated ? "   calibrated (95% interval)" : "") << "\n";
  for (const proto::ActionExplanation& a : e.actions()) {
    char p_learning[32] = "n/a";
    if (e.p_learning_available()) {
      std::snprintf(p_learning, sizeof(p_learning), "%.3f", a.p_learning());
    }
    char p_success[32] = "";
    if (success) {
      std::snprintf(p_success, sizeof(p_success), "  %9.3f", a.p_success());
    }
    std::string cal;
    for (const proto::CalibratedEstimate& c : a.calibrated()) {
      char part[96];
      std::snprintf(part, sizeof(part), "   %s %.2f [%.2f, %.2f]",
                    c.method().c_str(), c.value(), c.low(), c.high());
      cal += part;
    }
    char line[512];
    std::snprintf(
        line, sizeof(line),
        "%3u  %-26s %8.3f  %8s%s  %11.3f  %12.3f  %12.3f%s%s%s%s\n", a.action(),
        a.name().c_str(), a.q(), p_learning, p_success, a.p_introspection_raw(),
        a.p_introspection_rectified(), a.p_introspection_normalized(),
        a.introspection_defined() ? "" : "  (Q<=0: P=0)",
        a.action() == e.greedy_action() ? "  <- greedy" : "",
        a.action() == e.asked_action() && a.action() != e.greedy_action()
            ? "  <- asked"
            : "",
        cal.c_str());
    out << line;
  }
  if (!e.state().source().empty()) {
    out << "\nstate: " << e.state().source();
    if (e.state().source().rfind("actor", 0) == 0) {
      out << ", episode " << e.state().episode() << ", step "
          << e.state().step() << ", epsilon " << e.state().epsilon()
          << ", actor weights v" << e.state().actor_weights_version();
    }
    if (e.has_tiles_left_behind()) {
      out << ", tiles left behind " << e.tiles_left_behind();
    }
    if (e.has_lap_left()) {
      char lap[32];
      std::snprintf(lap, sizeof(lap), ", lap left %.0f%%",
                    100.0 * e.lap_left());
      out << lap;
    }
    out << "\n";
  }
  return out.str();
}

std::string FormatGroundTruth(const proto::GroundTruthReply& reply) {
  return reply.text();
}

std::string FormatResources(const proto::ResourcesReply& reply) {
  std::ostringstream out;
  out << "current (" << reply.current_size() << " processes, "
      << reply.rows_total() << " reports"
      << (reply.csv_path().empty() ? "" : ", ledger " + reply.csv_path())
      << "):\n"
      << kResourceHeader;
  for (const proto::ResourceRow& row : reply.current()) out << Row(row);
  if (reply.history_size() > 0) {
    out << "\nhistory (" << reply.history_size() << " rows, oldest first):\n"
        << kResourceHeader;
    for (const proto::ResourceRow& row : reply.history()) out << Row(row);
  }
  return out.str();
}

std::string ToJson(const google::protobuf::Message& message) {
  std::string json;
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  (void)google::protobuf::util::MessageToJsonString(message, &json, options);
  return json;
}

}  // namespace xgdrl::explainer
