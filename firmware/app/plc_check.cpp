/**
 * @file plc_check.cpp
 * @brief `plc-check --config FILE --states CSV`: both channels' checks on
 * joint states given directly (their input stages bypassed).
 *
 * Input: header q1_deg..q6_deg,qd1_deg_s..qd6_deg_s,qdd1_deg_s2..qdd6_deg_s2
 * and one state per row. Output (stdout), one row per state:
 * row,a_bits,b_bits,a_tcp_speed_m_s,b_tcp_speed_m_s,a_min_distance_m,
 * b_min_distance_m,a_max_approach_m_s,b_max_approach_m_s; bits are
 * "tcp,jvel,jacc,dist,vel", 1 = ok; a value a channel does not compute is nan.
 * Exit 0; 2 for a refused cell, bad usage, a bad header or a bad row (named
 * by its number, counted from 1 after the header).
 */
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numbers>

#include "firmware/adapt/channel_adapters.hpp"
#include "firmware/app/cli.hpp"
#include "firmware/config/config_loader.hpp"
#include "firmware/tools/dual_check.hpp"

namespace {

constexpr std::size_t kColumns = 18U;
constexpr std::size_t kLineCapacity = 4096U;
constexpr double kDegToRad = std::numbers::pi / 180.0;

constexpr const char* kUsage =
    "Usage: plc-check --config FILE --states CSV\n"
    "Both channels' checks on joint states given directly (their input stages\n"
    "bypassed).\n"
    "\n"
    "Options:\n"
    "  --config FILE    the cell file (TOML, docs/CONFIG.md)\n"
    "  --states CSV     the joint states: the header\n"
    "                   q1_deg..q6_deg,qd1_deg_s..qd6_deg_s,qdd1_deg_s2..qdd6_deg_s2\n"
    "                   and one state per row\n"
    "  -h, --help       print this text and exit\n"
    "\n"
    "Output (stdout), one row per state:\n"
    "  row,a_bits,b_bits,a_tcp_speed_m_s,b_tcp_speed_m_s,a_min_distance_m,\n"
    "  b_min_distance_m,a_max_approach_m_s,b_max_approach_m_s\n"
    "bits are \"tcp,jvel,jacc,dist,vel\" (1 = ok); a value a channel does not\n"
    "compute is nan.\n"
    "\n"
    "Exit status: 0 on success; 2 for a bad command line, a refused cell, a CSV\n"
    "that cannot be read, a bad header or a bad row (named by its number,\n"
    "counted from 1 after the header).\n";

enum : int { kOptConfig = plc::cli::kLongOnly, kOptStates };

constexpr option kOptions[] = {
    {"config", required_argument, nullptr, kOptConfig},
    {"states", required_argument, nullptr, kOptStates},
    {"help", no_argument, nullptr, 'h'},
    {nullptr, 0, nullptr, 0},
};

constexpr plc::cli::Program kProgram{"plc-check", kUsage, "-:h", kOptions};

struct Options {
  const char* config{nullptr};
  const char* states{nullptr};
};

/// @return plc::cli::kProceed, or the exit status (usage printed).
int parse(int argc, char** argv, Options& o) {
  const int status = plc::cli::parse(kProgram, argc, argv, [&o](int c, const char* arg) {
    if (c == kOptConfig) {
      o.config = arg;
    } else if (c == kOptStates) {
      o.states = arg;
    } else {
      return plc::cli::unexpected(kProgram, arg);
    }
    return plc::cli::kProceed;
  });
  if (status != plc::cli::kProceed) {
    return status;
  }
  if (o.config == nullptr) {
    return plc::cli::bad_usage(kProgram, "--config FILE is required");
  }
  if (o.states == nullptr) {
    return plc::cli::bad_usage(kProgram, "--states CSV is required");
  }
  return plc::cli::kProceed;
}

void strip_newline(char* line) {
  const std::size_t n = std::strlen(line);
  if (n > 0U && line[n - 1U] == '\n') {
    line[n - 1U] = '\0';
  }
  const std::size_t m = std::strlen(line);
  if (m > 0U && line[m - 1U] == '\r') {
    line[m - 1U] = '\0';
  }
}

bool header_ok(const char* line) {
  char expected[512] = "";
  std::size_t used = 0U;
  const char* groups[3][2] = {{"q", "_deg"}, {"qd", "_deg_s"}, {"qdd", "_deg_s2"}};
  for (const auto& g : groups) {
    for (int j = 1; j <= 6; ++j) {
      const int n = std::snprintf(expected + used, sizeof expected - used, "%s%s%d%s",
                                  used == 0U ? "" : ",", g[0], j, g[1]);
      if (n < 0) {
        return false;
      }
      used += static_cast<std::size_t>(n);
    }
  }
  return std::strcmp(line, expected) == 0;
}

/// Parse one data row of 18 finite numbers; false with the reason otherwise.
bool parse_row(char* line, double (&v)[kColumns], const char*& reason) {
  char* p = line;
  for (std::size_t c = 0U; c < kColumns; ++c) {
    char* end = nullptr;
    errno = 0;
    v[c] = std::strtod(p, &end);
    if (end == p || errno == ERANGE || !std::isfinite(v[c])) {
      reason = "a column is not a finite number";
      return false;
    }
    if (c + 1U < kColumns) {
      if (*end != ',') {
        reason = *end == '\0' ? "fewer than 18 columns" : "a column is not a number";
        return false;
      }
      p = end + 1;
    } else if (*end != '\0') {
      reason = *end == ',' ? "more than 18 columns" : "trailing characters after column 18";
      return false;
    }
  }
  return true;
}

/// Why a read just failed: errno, or EIO when the library left it unset.
int read_errno() {
  return errno != 0 ? errno : EIO;
}

void print_value(double v) {
  if (std::isnan(v)) {
    (void)std::printf(",nan");
  } else {
    (void)std::printf(",%.12g", v);
  }
}

/// Say why a channel refused the cell, if it did. @return whether it did
bool refused(const hal::Expected<plc::ChannelLimits, plc::ChannelRefusal>& limits) {
  if (limits) {
    return false;
  }
  std::array<char, plc::kRefusalTextCapacity> why{};
  plc::describe(limits.error(), why);
  (void)std::fprintf(stderr, "plc-check: cell refused: %s\n", why.data());
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  const int parsed = parse(argc, argv, opt);
  if (parsed != plc::cli::kProceed) {
    return parsed;
  }
  const char* config = opt.config;
  const char* states = opt.states;
  const hal::Expected<plc::CellConfig, plc::LoadError> loaded =
      plc::cli::load_cell(kProgram, config);
  if (!loaded) {
    return 2;
  }
  const plc::CellConfig& cell = loaded.value();
  // Each channel's limits first, for the reason of a refusal: the checks
  // refuse exactly what the limits refuse.
  if (refused(plc::channel_a_limits(cell)) || refused(plc::channel_b_limits(cell))) {
    return 2;
  }
  static plc::DualCheck checks;
  if (!checks.init(cell)) {
    (void)std::fprintf(stderr, "plc-check: a channel's checks refused the cell's parameters\n");
    return 2;
  }
  std::FILE* in = std::fopen(states, "r");
  if (in == nullptr) {
    (void)std::fprintf(stderr, "plc-check: %s: %s\n", states, std::strerror(errno));
    return 2;
  }
  static char line[kLineCapacity];
  errno = 0;
  if (std::fgets(line, sizeof line, in) == nullptr) {
    if (std::ferror(in) != 0) {
      (void)std::fprintf(stderr, "plc-check: %s: %s\n", states, std::strerror(read_errno()));
    } else {
      (void)std::fprintf(stderr, "plc-check: %s: empty file, expected the header\n", states);
    }
    (void)std::fclose(in);
    return 2;
  }
  strip_newline(line);
  if (!header_ok(line)) {
    (void)std::fprintf(stderr,
                       "plc-check: %s: the header must be q1_deg..q6_deg,qd1_deg_s..qd6_deg_s,"
                       "qdd1_deg_s2..qdd6_deg_s2\n",
                       states);
    (void)std::fclose(in);
    return 2;
  }
  (void)std::printf(
      "row,a_bits,b_bits,a_tcp_speed_m_s,b_tcp_speed_m_s,a_min_distance_m,b_min_distance_m,"
      "a_max_approach_m_s,b_max_approach_m_s\n");
  unsigned long row = 0U;
  int status = 0;
  while (std::fgets(line, sizeof line, in) != nullptr) {
    ++row;
    if (std::strchr(line, '\n') == nullptr && std::feof(in) == 0) {
      (void)std::fprintf(stderr, "plc-check: %s: row %lu: line too long\n", states, row);
      status = 2;
      break;
    }
    strip_newline(line);
    double v[kColumns];
    const char* reason = "";
    if (!parse_row(line, v, reason)) {
      (void)std::fprintf(stderr, "plc-check: %s: row %lu: %s\n", states, row, reason);
      status = 2;
      break;
    }
    plc::JointStateSi s;
    for (std::size_t k = 0U; k < plc::kJointCount; ++k) {
      s.q_rad[k] = v[k] * kDegToRad;
      s.qd_rad_s[k] = v[6U + k] * kDegToRad;
      s.qdd_rad_s2[k] = v[12U + k] * kDegToRad;
    }
    plc::ChannelVerdict a;
    plc::ChannelVerdict b;
    checks.evaluate(s, a, b);
    std::array<char, 6> abits{};
    std::array<char, 6> bbits{};
    plc::format_bits(a.bits, abits);
    plc::format_bits(b.bits, bbits);
    (void)std::printf("%lu,%s,%s", row, abits.data(), bbits.data());
    print_value(a.tcp_speed_m_s);
    print_value(b.tcp_speed_m_s);
    print_value(a.min_distance_m);
    print_value(b.min_distance_m);
    print_value(a.max_approach_m_s);
    print_value(b.max_approach_m_s);
    (void)std::printf("\n");
  }
  const int read_error = std::ferror(in) != 0 ? read_errno() : 0;
  (void)std::fclose(in);
  if (read_error != 0) {
    (void)std::fprintf(stderr, "plc-check: %s: read error: %s\n", states,
                       std::strerror(read_error));
    return 2;
  }
  if (std::fflush(stdout) != 0) {
    (void)std::fprintf(stderr, "plc-check: cannot write the output: %s\n", std::strerror(errno));
    return 2;
  }
  return status;
}
