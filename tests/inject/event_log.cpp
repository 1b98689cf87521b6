/**
 * @file event_log.cpp
 * @brief JSON lines of can-inject's log.
 */
#include "tests/inject/event_log.hpp"

#include <array>
#include <cerrno>
#include <cstring>

namespace inject {
namespace {

std::string quote(std::string_view s) {
  return "\"" + json_escape(s) + "\"";
}

/// The keys every line has, in this order: times, fault, cob_id, detail, frames.
std::string head(std::uint64_t t_mono_us, const ClockOffset& clock, std::string_view fault,
                 std::string_view cob_id, std::string_view detail, std::uint32_t frames) {
  return "{\"t_mono_us\":" + std::to_string(t_mono_us) +
         ",\"t_real_us\":" + std::to_string(clock.to_real(t_mono_us)) +
         ",\"fault\":" + quote(fault) + ",\"cob_id\":" + quote(cob_id) +
         ",\"detail\":" + quote(detail) + ",\"frames\":" + std::to_string(frames);
}

std::string number(double v) {
  std::array<char, 32> buf{};
  (void)std::snprintf(buf.data(), buf.size(), "%.17g", v);
  return std::string(buf.data());
}

}  // namespace

std::uint64_t ClockOffset::to_real(std::uint64_t mono_us) const {
  const std::int64_t r = static_cast<std::int64_t>(mono_us) + real_minus_mono_us;
  return r > 0 ? static_cast<std::uint64_t>(r) : 0U;
}

std::string json_escape(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c == '\r') {
      out += "\\r";
    } else if (u < 0x20U) {
      std::array<char, 8> buf{};
      (void)std::snprintf(buf.data(), buf.size(), "\\u%04x", static_cast<unsigned>(u));
      out += buf.data();
    } else {
      out += c;
    }
  }
  return out;
}

std::string format_entry(const LogEntry& e, const ClockOffset& clock) {
  return head(e.t_mono_us, clock, e.fault, e.cob_id, e.detail, e.frames) +
         ",\"spec\":" + quote(e.spec) + ",\"to\":" + quote(e.to) +
         ",\"t_last_mono_us\":" + std::to_string(e.t_last_mono_us) +
         ",\"t_last_real_us\":" + std::to_string(clock.to_real(e.t_last_mono_us)) + "}";
}

std::string format_start(const Options& o, std::uint64_t now_mono_us, std::uint64_t origin_mono_us,
                         const ClockOffset& clock) {
  std::string args;
  for (const std::string& a : o.args) {
    args += (args.empty() ? "" : ",") + quote(a);
  }
  std::string faults;
  for (const FaultSpec& f : o.faults) {
    faults += (faults.empty() ? "" : ",") + quote(f.text);
  }
  std::string kinds;
  for (const RandomKind& k : o.random_kinds) {
    kinds += (kinds.empty() ? "" : ",") + quote(random_kind_text(k));
  }
  const std::string detail = "forwarding " + o.robot_if + " (robot) <-> " + o.plc_if + " (plc)";
  return head(now_mono_us, clock, "start", "", detail, 0U) + ",\"args\":[" + args + "]" +
         ",\"robot\":" + quote(o.robot_if) + ",\"plc\":" + quote(o.plc_if) +
         ",\"origin_mono_us\":" + std::to_string(origin_mono_us) +
         ",\"origin_real_us\":" + std::to_string(clock.to_real(origin_mono_us)) +
         ",\"start_delay_us\":" + std::to_string(o.start_delay_us) +
         ",\"seed\":" + std::to_string(o.seed) + ",\"random_rate\":" + number(o.random_rate) +
         ",\"random_kinds\":[" + (o.random_rate > 0.0 ? kinds : "") + "],\"faults\":[" + faults +
         "]}";
}

std::string format_stop(const Counters& c, const IoCounters& io, std::uint64_t now_mono_us,
                        const ClockOffset& clock) {
  const auto field = [](const char* name, std::uint64_t v) {
    return ",\"" + std::string(name) + "\":" + std::to_string(v);
  };
  return head(now_mono_us, clock, "stop", "", "stopped by a signal", 0U) +
         field("received_from_robot", c.received_from_robot) +
         field("received_from_plc", c.received_from_plc) +
         field("forwarded_robot_to_plc", c.forwarded_robot_to_plc) +
         field("forwarded_plc_to_robot", c.forwarded_plc_to_robot) + field("dropped", c.dropped) +
         field("withheld_by_flood", c.withheld_by_flood) + field("delayed", c.delayed) +
         field("reordered", c.reordered) + field("modified", c.modified) +
         field("injected", c.injected) + field("error_frames_sent", c.error_frames_sent) +
         field("error_frames_received", c.error_frames_received) +
         field("send_failed_robot", io.send_failed_robot) +
         field("send_failed_plc", io.send_failed_plc) + "}";
}

EventLog::~EventLog() {
  (void)close();
}

bool EventLog::open(const std::string& path, std::string& error) {
  (void)close();
  if (path.empty()) {
    file_ = stdout;
    owned_ = false;
    return true;
  }
  file_ = std::fopen(path.c_str(), "w");
  if (file_ == nullptr) {
    error = "cannot open the log '" + path + "': " + std::strerror(errno);
    return false;
  }
  owned_ = true;
  return true;
}

bool EventLog::write_line(const std::string& line) {
  if (file_ == nullptr) {
    return false;
  }
  const bool ok = std::fwrite(line.data(), 1U, line.size(), file_) == line.size() &&
                  std::fputc('\n', file_) != EOF && std::fflush(file_) == 0;
  return ok;
}

bool EventLog::close() {
  bool ok = true;
  if (file_ != nullptr) {
    ok = owned_ ? std::fclose(file_) == 0 : std::fflush(file_) == 0;
  }
  file_ = nullptr;
  owned_ = false;
  return ok;
}

}  // namespace inject
