/**
 * @file plc_limits.cpp
 * @brief `plc-limits --config FILE`: the derived limits of both channels as TOML.
 *
 * Exit status: 0 when the file is accepted and both channels agree (signature
 * equal, every value within 1e-9 relative); 1 when they do not; 2 when the file
 * is refused, the command line is wrong or the report could not be written.
 */
#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>

#include "firmware/adapt/channel_adapters.hpp"
#include "firmware/app/cli.hpp"
#include "firmware/config/config_loader.hpp"

namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
/// Agreement: |a - b| <= 1e-9 * max(|a|, |b|, 1) (the floor covers zero values).
constexpr double kRelTolerance = 1e-9;

bool agree(double a, double b) {
  const double scale = std::max({std::fabs(a), std::fabs(b), 1.0});
  return std::fabs(a - b) <= kRelTolerance * scale;
}

template <std::size_t N>
bool agree_all(const std::array<double, N>& a, const std::array<double, N>& b) {
  bool ok = true;
  for (std::size_t i = 0U; i < N; ++i) {
    ok = ok && agree(a[i], b[i]);
  }
  return ok;
}

template <std::size_t N>
void print_array(const char* key, const std::array<double, N>& v, double scale) {
  (void)std::printf("%s = [", key);
  for (std::size_t i = 0U; i < N; ++i) {
    (void)std::printf("%s%.12g", i == 0U ? "" : ", ", v[i] * scale);
  }
  (void)std::printf("]\n");
}

void print_channel(const char* name, const plc::ChannelLimits& l) {
  (void)std::printf("\n[%s]\n", name);
  print_array("qdot_ub_deg_s", l.qdot_ub_rad_s, kRadToDeg);
  print_array("qddot_ub_deg_s2", l.qddot_ub_rad_s2, kRadToDeg);
  (void)std::printf("min_distance_m = %.12g\n", l.min_distance_m);
  (void)std::printf("max_rel_velocity_m_s = %.12g\n", l.max_rel_velocity_m_s);
  print_array("tcp_ref_m", l.tcp_ref_m, 1.0);
  (void)std::printf("signature = \"0x%08X\"\n", l.signature);
}

constexpr const char* kUsage =
    "Usage: plc-limits --config FILE\n"
    "The derived limits of both channels for a cell, as TOML on stdout: the\n"
    "configuration signature, then each channel's joint velocity and\n"
    "acceleration bounds, minimum distance, maximum relative velocity, TCP\n"
    "reference point and signature (eq. 1, eq. 2, docs/CONFIG.md).\n"
    "\n"
    "Options:\n"
    "  --config FILE    the cell file (TOML, docs/CONFIG.md)\n"
    "  -h, --help       print this text and exit\n"
    "\n"
    "Exit status: 0 when the file is accepted and both channels agree (signature\n"
    "equal, every value within 1e-9 relative); 1 when they do not; 2 for a bad\n"
    "command line, a refused file or a report that could not be written.\n";

enum : int { kOptConfig = plc::cli::kLongOnly };

constexpr option kOptions[] = {
    {"config", required_argument, nullptr, kOptConfig},
    {"help", no_argument, nullptr, 'h'},
    {nullptr, 0, nullptr, 0},
};

constexpr plc::cli::Program kProgram{"plc-limits", kUsage, "-:h", kOptions};

/// @return plc::cli::kProceed with @p config set, or the exit status (usage printed).
int parse(int argc, char** argv, const char*& config) {
  const int status = plc::cli::parse(kProgram, argc, argv, [&config](int c, const char* arg) {
    if (c != kOptConfig) {
      return plc::cli::unexpected(kProgram, arg);
    }
    config = arg;
    return plc::cli::kProceed;
  });
  if (status == plc::cli::kProceed && config == nullptr) {
    return plc::cli::bad_usage(kProgram, "--config FILE is required");
  }
  return status;
}

/// Say why a channel refused the cell, if it did. @return whether it did
bool refused(const hal::Expected<plc::ChannelLimits, plc::ChannelRefusal>& limits) {
  if (limits) {
    return false;
  }
  std::array<char, plc::kRefusalTextCapacity> why{};
  plc::describe(limits.error(), why);
  (void)std::fprintf(stderr, "plc-limits: cell refused: %s\n", why.data());
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  const char* config = nullptr;
  const int parsed = parse(argc, argv, config);
  if (parsed != plc::cli::kProceed) {
    return parsed;
  }
  const hal::Expected<plc::CellConfig, plc::LoadError> loaded =
      plc::cli::load_cell(kProgram, config);
  if (!loaded) {
    return 2;
  }
  const plc::CellConfig& cell = loaded.value();
  const hal::Expected<plc::ChannelLimits, plc::ChannelRefusal> a_limits =
      plc::channel_a_limits(cell);
  const hal::Expected<plc::ChannelLimits, plc::ChannelRefusal> b_limits =
      plc::channel_b_limits(cell);
  if (refused(a_limits) || refused(b_limits)) {
    return 2;
  }
  const plc::ChannelLimits& a = a_limits.value();
  const plc::ChannelLimits& b = b_limits.value();
  (void)std::printf("# Derived limits of %s (eq. 1, eq. 2, CONFIG.md defaults)\n", config);
  (void)std::printf("signature = \"0x%08X\"\n", a.signature);
  print_channel("channel_a", a);
  print_channel("channel_b", b);

  const bool same = a.signature == b.signature && agree_all(a.qdot_ub_rad_s, b.qdot_ub_rad_s) &&
                    agree_all(a.qddot_ub_rad_s2, b.qddot_ub_rad_s2) &&
                    agree(a.min_distance_m, b.min_distance_m) &&
                    agree(a.max_rel_velocity_m_s, b.max_rel_velocity_m_s) &&
                    agree_all(a.tcp_ref_m, b.tcp_ref_m);
  if (std::fflush(stdout) != 0 || std::ferror(stdout) != 0) {
    (void)std::fprintf(stderr, "plc-limits: could not write the report: %s\n",
                       std::strerror(errno));
    return 2;
  }
  if (!same) {
    (void)std::fprintf(
        stderr,
        "plc-limits: channel A and channel B disagree (signature or a value beyond 1e-9 "
        "relative)\n");
    return 1;
  }
  return 0;
}
