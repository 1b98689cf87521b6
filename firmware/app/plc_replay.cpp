/**
 * @file plc_replay.cpp
 * @brief `plc-replay --config FILE [--field IF] LOG`: both channels and the
 * voter on a candump log, in virtual time taken from the log's timestamps,
 * with the internal link simulated (100 us per frame). Deterministic.
 *
 * Only frames of the field interface (the cell's, or --field) are fed, and
 * of those not the STO frames 0x101/0x102: they are the PLC's own output in
 * the recording. CSV on stdout, one row per cycle:
 *   counter,time_s,a_bits,b_bits,a_sto,b_sto,state
 * bits are "tcp,jvel,jacc,dist,vel,inputs,handle" (1 = ok), a_sto and b_sto
 * the command byte each channel sent (A5 or 00), state channel A's PLC state
 * (both channels' when they differ, as "a/b"). Exit 0; 2 for a refused cell,
 * bad usage or an unreadable log (line number named).
 */
#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

#include "firmware/app/cli.hpp"
#include "firmware/config/config_loader.hpp"
#include "firmware/tools/bus_log_file.hpp"
#include "firmware/tools/virtual_plc.hpp"

namespace {

constexpr std::uint32_t kLinkLatency_us = 100U;

/// Pairs channel A's and channel B's vote of each counter into a CSV row.
class Rows final : public plc::CycleListener {
 public:
  void on_vote(plc::ChannelId id, const plc::CycleRecord& r) override {
    Pending& mine = id == plc::ChannelId::kA ? a_ : b_;
    const Pending& other = id == plc::ChannelId::kA ? b_ : a_;
    if (mine.valid) {
      flush();  // this side voted twice before the other: print what there is
    }
    if (other.valid && other.r.counter != r.counter) {
      flush();  // the other side's vote has no partner: a row of its own
    }
    mine = Pending{true, r};
    if (other.valid) {
      flush();
    }
  }
  void flush() {
    if (!a_.valid && !b_.valid) {
      return;
    }
    const plc::CycleRecord& any = a_.valid ? a_.r : b_.r;
    char abits[8];
    char bbits[8];
    bits(a_, abits);
    bits(b_, bbits);
    (void)std::printf("%u,%.6f,%s,%s,%s,%s,", any.counter, static_cast<double>(any.time_us) * 1e-6,
                      abits, bbits, sto(a_), sto(b_));
    if (a_.valid && b_.valid && a_.r.state != b_.r.state) {
      (void)std::printf("%u/%u\n", static_cast<unsigned>(a_.r.state),
                        static_cast<unsigned>(b_.r.state));
    } else {
      (void)std::printf("%u\n", static_cast<unsigned>(any.state));
    }
    a_.valid = false;
    b_.valid = false;
    ++rows_;
  }
  [[nodiscard]] unsigned long rows() const { return rows_; }

 private:
  struct Pending {
    bool valid{false};
    plc::CycleRecord r{};
  };
  static void bits(const Pending& p, char (&out)[8]) {
    // The columns of the CSV's bits, in the order of the file comment.
    constexpr std::uint8_t kColumns[7] = {
        canp::kVerdictTcp,    canp::kVerdictJointVel, canp::kVerdictJointAcc, canp::kVerdictRelDist,
        canp::kVerdictRelVel, canp::kVerdictInputs,   canp::kVerdictHandle};
    for (std::size_t i = 0U; i < 7U; ++i) {
      out[i] = !p.valid ? '-' : ((p.r.own_bits & kColumns[i]) != 0U ? '1' : '0');
    }
    out[7] = '\0';
  }
  static const char* sto(const Pending& p) {
    return !p.valid ? "--" : (p.r.command == canp::kTorquePermitted ? "A5" : "00");
  }
  Pending a_{};
  Pending b_{};
  unsigned long rows_{0U};
};

constexpr const char* kUsage =
    "Usage: plc-replay --config FILE [--field IF] LOG\n"
    "Both channels and the voter on a candump log (candump -l or -L), in virtual\n"
    "time taken from the log's timestamps, with the internal link simulated\n"
    "(100 us per frame). Deterministic. Only the frames of the field interface\n"
    "are fed, and of those not the STO frames 0x101/0x102: they are the PLC's\n"
    "own output in the recording.\n"
    "\n"
    "Options:\n"
    "  --config FILE    the cell file (TOML, docs/CONFIG.md)\n"
    "  --field IF       the interface whose frames are fed (default: the cell's\n"
    "                   bus.field)\n"
    "  -h, --help       print this text and exit\n"
    "\n"
    "Output (stdout): CSV, one row per cycle:\n"
    "  counter,time_s,a_bits,b_bits,a_sto,b_sto,state\n"
    "bits are \"tcp,jvel,jacc,dist,vel,inputs,handle\" (1 = ok), a_sto and b_sto\n"
    "the command byte each channel sent (A5 or 00), state channel A's PLC state\n"
    "(both channels' as \"a/b\" when they differ).\n"
    "\n"
    "Exit status: 0 on success; 2 for a bad command line, a refused cell, an\n"
    "unreadable log (its line named) or an output that cannot be written.\n";

enum : int { kOptConfig = plc::cli::kLongOnly, kOptField };

constexpr option kOptions[] = {
    {"config", required_argument, nullptr, kOptConfig},
    {"field", required_argument, nullptr, kOptField},
    {"help", no_argument, nullptr, 'h'},
    {nullptr, 0, nullptr, 0},
};

constexpr plc::cli::Program kProgram{"plc-replay", kUsage, "-:h", kOptions};

struct Options {
  const char* config{nullptr};
  const char* field{nullptr};
  const char* log_path{nullptr};
};

/// One option or operand of the command line (plc::cli::parse's handler).
int on_option(Options& o, int c, const char* arg) {
  switch (c) {
    case kOptConfig:
      o.config = arg;
      return plc::cli::kProceed;
    case kOptField:
      o.field = arg;
      return plc::cli::kProceed;
    default:
      if (o.log_path != nullptr) {
        return plc::cli::unexpected(kProgram, arg);
      }
      o.log_path = arg;
      return plc::cli::kProceed;
  }
}

/// @return plc::cli::kProceed, or the exit status (usage printed).
int parse(int argc, char** argv, Options& o) {
  const int status = plc::cli::parse(kProgram, argc, argv,
                                     [&o](int c, const char* arg) { return on_option(o, c, arg); });
  if (status != plc::cli::kProceed) {
    return status;
  }
  if (o.config == nullptr) {
    return plc::cli::bad_usage(kProgram, "--config FILE is required");
  }
  if (o.log_path == nullptr) {
    return plc::cli::bad_usage(kProgram, "LOG is required");
  }
  return plc::cli::kProceed;
}

/// A recorded frame the PLC is fed: one of @p iface, and not the PLC's own STO output.
bool is_input(const canp::LogRecord& rec, const char* iface) {
  return std::strcmp(rec.iface.data(), iface) == 0 &&
         (rec.frame.flags != 0U || (rec.frame.id != canp::kStoCobId &&
                                    rec.frame.id != canp::inverted_cob_id(canp::kStoCobId)));
}

/**
 * Feed the input frames of @p reader to both channels in virtual time, the
 * rows to @p rows. @return 0, or 2 with the reason printed.
 */
int replay(const plc::CellConfig& cell, const char* iface, canp::LogReader& reader, Rows& rows) {
  auto plc_pair = std::make_unique<plc::VirtualPlc>();  // start-up: one allocation
  bool started = false;
  std::uint64_t t_us = 0U;
  canp::LogRecord rec;
  canp::LogReader::Next next = reader.next(rec);
  for (; next == canp::LogReader::Next::record; next = reader.next(rec)) {
    if (!is_input(rec, iface)) {
      continue;
    }
    t_us = rec.seconds * 1000000U + rec.nanoseconds / 1000U;
    if (!started) {
      // Virtual time starts one period before the first frame, as if powered up then.
      const hal::Expected<void, plc::StartRefusal> up =
          plc_pair->init(cell, nullptr, nullptr, kLinkLatency_us, t_us - cell.cycle.period_us);
      if (!up) {
        std::array<char, plc::kRefusalTextCapacity> why{};
        plc::describe(up.error(), why);
        (void)std::fprintf(stderr, "plc-replay: cell refused: %s\n", why.data());
        return 2;
      }
      plc_pair->engine(plc::ChannelId::kA).set_listener(&rows);
      plc_pair->engine(plc::ChannelId::kB).set_listener(&rows);
      started = true;
    }
    plc_pair->run_until(t_us);
    if (!plc_pair->inject(rec.frame, t_us)) {
      (void)std::fprintf(stderr, "plc-replay: virtual bus overflow at line %u\n",
                         reader.line_number());
      return 2;
    }
  }
  if (next == canp::LogReader::Next::error) {
    (void)std::fprintf(stderr, "plc-replay: %s\n", reader.error().message.data());
    return 2;
  }
  if (started) {
    plc_pair->run_until(t_us + 2U * std::uint64_t{cell.cycle.period_us});
    rows.flush();
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  const int parsed = parse(argc, argv, opt);
  if (parsed != plc::cli::kProceed) {
    return parsed;
  }
  const hal::Expected<plc::CellConfig, plc::LoadError> loaded =
      plc::cli::load_cell(kProgram, opt.config);
  if (!loaded) {
    return 2;
  }
  const plc::CellConfig& cell = loaded.value();
  const char* iface = opt.field != nullptr ? opt.field : cell.bus.field.data();
  canp::LogReader reader;
  if (!reader.open(opt.log_path)) {
    (void)std::fprintf(stderr, "plc-replay: %s\n", reader.error().message.data());
    return 2;
  }
  Rows rows;
  (void)std::printf("counter,time_s,a_bits,b_bits,a_sto,b_sto,state\n");
  const int status = replay(cell, iface, reader, rows);
  if (status != 0) {
    return status;
  }
  (void)reader.close();
  if (std::fflush(stdout) != 0) {
    (void)std::fprintf(stderr, "plc-replay: cannot write the output: %s\n", std::strerror(errno));
    return 2;
  }
  return 0;
}
