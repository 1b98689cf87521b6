/**
 * @file view_main.cpp
 * @brief `plc-view --config CELL [--bus IF] [--link IF] [--log FILE]...
 * [--port N] [--www DIR] [--export FILE.html]`: the cell seen from the bus,
 * in a local web page (docs/VIEW.md).
 *
 * A monitor, not a safety function: it listens to the field bus and the
 * internal link (or reads a recording of them) and never sends a frame.
 * Everything that can be refused (the cell, a log's malformed line, an
 * interface, the port) is refused before anything is served.
 */
#include <poll.h>
#include <pthread.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "can_protocol/icd.hpp"
#include "can_protocol/link.hpp"
#include "firmware/app/cli.hpp"
#include "hal/socketcan_port.hpp"
#include "sim/plant_kinematics.hpp"
#include "sim/view/recording.hpp"
#include "sim/view/server.hpp"
#include "sim/view/timeline.hpp"
#include "sim/view/view_json.hpp"

namespace {

constexpr const char* kUsage =
    "Usage: plc-view --config CELL [--log FILE]... [--bus IF] [--link IF]\n"
    "                [--port N] [--www DIR] [--export FILE.html]\n"
    "The cell seen from the bus: a local web page (http://127.0.0.1:PORT/) that\n"
    "shows the robot's capsules posed from the encoder frames, the operator's\n"
    "capsule, the closest pair, the TCP speed, the minimum distance and the\n"
    "approach velocity against their limits, the STO halves, the PLC state and\n"
    "the trip cause (docs/VIEW.md). A monitor, not a safety function: it only\n"
    "listens and never sends a frame. Without --log it listens to the buses.\n"
    "\n"
    "Options:\n"
    "  --config CELL      the cell file (TOML, docs/CONFIG.md): DH, tool, capsules,\n"
    "                     operator, limits, timing, bus names\n"
    "  --log FILE         a candump log (candump -l) to play in the page; given\n"
    "                     twice, two logs merged in time (the field bus and the\n"
    "                     link recorded apart); read whole, a malformed line refused\n"
    "  --bus IF           the field-bus interface to listen to (default: the\n"
    "                     cell's bus.field)\n"
    "  --link IF          the internal link's interface to listen to (default: the\n"
    "                     cell's bus.link)\n"
    "  --port N           serve on 127.0.0.1:N, 1..65535 (default 8470)\n"
    "  --www DIR          the page's files (default build/view/www)\n"
    "  --export FILE.html with --log: write one self-contained page (DIR's\n"
    "                     standalone.html with the scene and the timeline inlined)\n"
    "                     and exit, serving nothing\n"
    "  -h, --help         print this text and exit\n"
    "\n"
    "Exit status: 0 after --export, or when stopped by SIGINT or SIGTERM; 1 when\n"
    "serving failed; 2 for a bad command line, a refused cell, a log that cannot\n"
    "be read or has a malformed line, an interface that cannot be opened, a port\n"
    "that cannot be listened on, or an export that cannot be written.\n";

enum : int {
  kOptConfig = plc::cli::kLongOnly,
  kOptLog,
  kOptBus,
  kOptLink,
  kOptPort,
  kOptWww,
  kOptExport,
};

constexpr option kOptions[] = {
    {"config", required_argument, nullptr, kOptConfig},
    {"log", required_argument, nullptr, kOptLog},
    {"bus", required_argument, nullptr, kOptBus},
    {"link", required_argument, nullptr, kOptLink},
    {"port", required_argument, nullptr, kOptPort},
    {"www", required_argument, nullptr, kOptWww},
    {"export", required_argument, nullptr, kOptExport},
    {"help", no_argument, nullptr, 'h'},
    {nullptr, 0, nullptr, 0},
};

constexpr plc::cli::Program kProgram{"plc-view", kUsage, "-:h", kOptions};

constexpr int kDefaultPort = 8470;
/// The page's placeholder in standalone.html, replaced by the data.
constexpr const char* kPlaceholder = "/*PLC_VIEW_DATA*/";
/// Logs at most (the field bus and the link).
constexpr std::size_t kMaxLogs = 2U;
/// A bus keeps this many seconds of samples for /api/timeline (the strip chart's 10 s).
constexpr double kRecent_s = 10.0;

struct Options {
  std::string config;
  std::vector<std::string> logs;
  std::string bus;
  std::string link;
  int port{kDefaultPort};
  std::string www{"build/view/www"};
  std::string export_path;
};

int on_option(Options& o, int c, const char* arg) {
  unsigned long v = 0U;
  switch (c) {
    case kOptConfig:
      o.config = arg;
      break;
    case kOptLog:
      if (o.logs.size() == kMaxLogs) {
        return plc::cli::bad_usage(kProgram, "--log is given at most twice");
      }
      o.logs.emplace_back(arg);
      break;
    case kOptBus:
      o.bus = arg;
      break;
    case kOptLink:
      o.link = arg;
      break;
    case kOptPort:
      if (!plc::cli::parse_unsigned(arg, 1U, 65535U, v)) {
        return plc::cli::bad_value(kProgram, "--port", arg, "is not 1..65535");
      }
      o.port = static_cast<int>(v);
      break;
    case kOptWww:
      o.www = arg;
      break;
    case kOptExport:
      o.export_path = arg;
      break;
    default:
      return plc::cli::unexpected(kProgram, arg);
  }
  return plc::cli::kProceed;
}

int fail(const std::string& message) {
  (void)std::fprintf(stderr, "plc-view: %s\n", message.c_str());
  return plc::cli::kExitUsage;
}

std::string base_name(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1U);
}

/// The whole of @p path into @p out; false with @p error (the system's reason).
bool read_file(const std::string& path, std::string& out, std::string& error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    error = path + ": " + std::strerror(errno);
    return false;
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) {
    error = path + ": read failed";
    return false;
  }
  out = text.str();
  return true;
}

/// `--export`: standalone.html with the data in place of its one placeholder.
int export_page(const Options& o, const std::string& scene, const std::string& timeline) {
  const std::string template_path = o.www + "/standalone.html";
  std::string page;
  std::string error;
  if (!read_file(template_path, page, error)) {
    return fail("cannot read the page's template: " + error);
  }
  const std::size_t at = page.find(kPlaceholder);
  if (at == std::string::npos || page.find(kPlaceholder, at + 1U) != std::string::npos) {
    return fail(template_path + ": not exactly one " + kPlaceholder + " in it");
  }
  const std::string data = "window.PLC_VIEW_SCENE = " + view::script_safe(scene) +
                           ";\nwindow.PLC_VIEW_TIMELINE = " + view::script_safe(timeline) + ";";
  page.replace(at, std::strlen(kPlaceholder), data);
  std::FILE* f = std::fopen(o.export_path.c_str(), "wb");
  if (f == nullptr) {
    return fail(o.export_path + ": " + std::strerror(errno));
  }
  const bool written = std::fwrite(page.data(), 1U, page.size(), f) == page.size();
  if (std::fclose(f) != 0 || !written) {
    return fail(o.export_path + ": write failed");
  }
  return 0;
}

/// SIGINT and SIGTERM, blocked in every thread and taken by one (sigwait).
sigset_t stop_signals() {
  sigset_t set;
  (void)sigemptyset(&set);
  (void)sigaddset(&set, SIGINT);
  (void)sigaddset(&set, SIGTERM);
  return set;
}

/// The field-bus COB-IDs the view reads: the encoders, the handle, the STO pair.
std::vector<hal::CanFilter> field_filters() {
  std::vector<hal::CanFilter> f;
  for (std::size_t axis = 1U; axis <= canp::kAxisCount; ++axis) {
    const std::uint16_t id = canp::encoder_cob_id(axis);
    f.push_back(hal::CanFilter{id, 0x7FFU});
    f.push_back(hal::CanFilter{canp::inverted_cob_id(id), 0x7FFU});
  }
  for (const std::uint16_t id : {canp::kHandleCobId, canp::kStoCobId}) {
    f.push_back(hal::CanFilter{id, 0x7FFU});
    f.push_back(hal::CanFilter{canp::inverted_cob_id(id), 0x7FFU});
  }
  return f;
}

/**
 * @brief Open @p port on @p iface to receive only. The view is a monitor:
 * nothing in it ever calls send() on these ports, so a fault of the view
 * cannot put a frame on a safety bus (a raw socket that never writes is
 * invisible to the other nodes).
 */
bool open_listener(hal::SocketCanPort& port, const std::string& iface, const char* what,
                   const std::vector<hal::CanFilter>& filters, std::string& error) {
  const hal::CanStatus s = port.open(iface.c_str());
  if (s != hal::CanStatus::kOk) {
    error = "cannot open the " + std::string{what} + " interface " + iface + ": " +
            hal::can_status_name(s);
    return false;
  }
  if (port.set_filters(filters.data(), filters.size()) != hal::CanStatus::kOk) {
    error = "cannot set the receive filters on " + iface;
    return false;
  }
  return true;
}

/// The bus thread: both ports' frames in receive order into the timeline, each sample published.
void listen_buses(hal::SocketCanPort& field, hal::SocketCanPort& link, view::Timeline& timeline,
                  view::Server& server, const std::atomic<bool>& stopping) {
  constexpr int kPollMs = 100;
  std::vector<hal::RxFrame> batch(2U * hal::SocketCanPort::kMaxBatch);
  view::Sample sample;
  std::string json;
  while (!stopping.load()) {
    pollfd fds[2] = {{field.native_handle(), POLLIN, 0}, {link.native_handle(), POLLIN, 0}};
    const int ready = ::poll(fds, 2U, kPollMs);
    if (ready < 0 && errno != EINTR) {
      (void)std::fprintf(stderr, "plc-view: poll: %s\n", std::strerror(errno));
      break;
    }
    std::size_t n = 0U;
    n += field.receive_batch(batch.data(), hal::SocketCanPort::kMaxBatch).count;
    n += link.receive_batch(batch.data() + n, hal::SocketCanPort::kMaxBatch).count;
    std::stable_sort(
        batch.begin(), batch.begin() + static_cast<std::ptrdiff_t>(n),
        [](const hal::RxFrame& a, const hal::RxFrame& b) { return a.rx_time_us < b.rx_time_us; });
    for (std::size_t i = 0U; i < n; ++i) {
      if (timeline.on_frame(batch[i].frame, batch[i].rx_time_us, sample)) {
        json.clear();
        view::append_sample_json(json, sample);
        server.publish(json);
      }
    }
  }
}

/// Serve until SIGINT or SIGTERM; @p work (if any) runs in a thread of its own meanwhile.
template <typename Work>
int serve(view::Server& server, const Options& o, Work work) {
  std::atomic<bool> stopping{false};
  // Blocked before any thread starts (httplib's start in run()), so that
  // every thread inherits it and only the waiter takes the signal.
  const sigset_t signals = stop_signals();
  (void)pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  std::thread waiter([&] {
    int sig = 0;
    (void)sigwait(&signals, &sig);
    stopping.store(true);
    server.stop();
  });
  std::thread worker([&] { work(stopping); });
  (void)std::fprintf(stderr, "plc-view: serving http://127.0.0.1:%d/ (Ctrl-C stops)\n", o.port);
  const bool served = server.run();
  if (!stopping.load()) {
    // Blocked in every thread, so only the waiter takes it: it ends, then the worker.
    (void)::kill(::getpid(), SIGTERM);
  }
  waiter.join();
  worker.join();
  if (!served) {
    (void)std::fprintf(stderr, "plc-view: serving on 127.0.0.1:%d failed\n", o.port);
    return 1;
  }
  return 0;
}

int run_log(const Options& o, const plc::CellConfig& cell) {
  std::vector<view::Sample> samples;
  bool link_seen = false;
  std::string error;
  if (!view::load_recording(cell, o.logs, samples, link_seen, error)) {
    return fail(error);
  }
  sim::PlantKinematics kin;
  if (!kin.init(cell.robot)) {
    return fail("the cell's DH table is not usable");
  }
  const std::string scene =
      view::scene_json(view::make_scene(cell, kin, "log", base_name(o.logs[0])));
  std::string timeline = view::timeline_json(samples);
  if (!o.export_path.empty()) {
    return export_page(o, scene, timeline);
  }
  view::Server server;
  if (!server.bind(o.port, o.www, error)) {
    return fail(error);
  }
  server.set_scene(scene);
  server.set_timeline(std::move(timeline));
  (void)std::fprintf(stderr, "plc-view: %zu samples from %s%s\n", samples.size(), o.logs[0].c_str(),
                     link_seen ? "" : " (no link frames: cause unknown)");
  return serve(server, o, [](const std::atomic<bool>& /*stopping*/) {});
}

int run_bus(const Options& o, const plc::CellConfig& cell) {
  const std::string field_if = o.bus.empty() ? cell.bus.field.data() : o.bus;
  const std::string link_if = o.link.empty() ? cell.bus.link.data() : o.link;
  std::string error;
  view::Timeline timeline;
  if (!timeline.init(cell, error)) {
    return fail(error);
  }
  hal::SocketCanPort field;
  hal::SocketCanPort link;
  const std::vector<hal::CanFilter> verdicts = {{canp::kLinkVerdictA, 0x7FFU},
                                                {canp::kLinkVerdictB, 0x7FFU}};
  if (!open_listener(field, field_if, "field-bus", field_filters(), error) ||
      !open_listener(link, link_if, "link", verdicts, error)) {
    return fail(error);
  }
  view::Server server;
  if (!server.bind(o.port, o.www, error)) {
    return fail(error);
  }
  server.set_scene(
      view::scene_json(view::make_scene(cell, timeline.kinematics(), "bus", field_if)));
  const double period_s = static_cast<double>(cell.cycle.period_us) * 1e-6;
  server.enable_stream(static_cast<std::size_t>(kRecent_s / period_s));
  return serve(server, o, [&](const std::atomic<bool>& stopping) {
    listen_buses(field, link, timeline, server, stopping);
  });
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  const int parsed = plc::cli::parse(kProgram, argc, argv,
                                     [&o](int c, const char* arg) { return on_option(o, c, arg); });
  if (parsed != plc::cli::kProceed) {
    return parsed;
  }
  if (o.config.empty()) {
    return plc::cli::bad_usage(kProgram, "--config CELL is required");
  }
  if (!o.logs.empty() && (!o.bus.empty() || !o.link.empty())) {
    return plc::cli::bad_usage(kProgram, "--log plays a recording: no --bus or --link with it");
  }
  if (!o.export_path.empty() && o.logs.empty()) {
    return plc::cli::bad_usage(kProgram, "--export needs --log FILE");
  }
  const hal::Expected<plc::CellConfig, plc::LoadError> loaded =
      plc::cli::load_cell(kProgram, o.config.c_str());
  if (!loaded) {
    return plc::cli::kExitUsage;
  }
  return o.logs.empty() ? run_bus(o, loaded.value()) : run_log(o, loaded.value());
}
