/**
 * @file worst_case.cpp
 * @brief Worst-case cycle times of both channels. Pinned to one core,
 * memory locked, warmed up, then >= 1,000,000 full cycles per channel
 * (CoreA::cycle / CoreB::cycle, input stage included) on a smooth,
 * consecutive trajectory, timed by CLOCK_MONOTONIC per cycle. Heap
 * allocations during the timed cycles are counted as in
 * tests/unit/test_no_heap.cpp (must be 0). Reported, never asserted.
 */
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <vector>

#include "firmware/adapt/channel_cores.hpp"
#include "firmware/app/cli.hpp"
#include "tests/bench/bench_pool.hpp"
#include "tests/support/cells.hpp"
#include "tests/support/counting_malloc.hpp"

namespace {

constexpr std::size_t kCycles = 1000000U;
constexpr std::size_t kWarmup = 20000U;
constexpr int kCore = 1;

std::int64_t now_ns() {
  timespec t{};
  (void)clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1000000000LL + t.tv_nsec;
}

/// Cycle n of a smooth motion of every joint: q_k = c_k + A_k sin(w_k t + phi_k)
/// with A_k w_k = 0.15 qdot_max and A_k w_k^2 <= 0.15 qddot_max, so that the
/// input stages accept every cycle and the checks run every time.
plc::EncoderCycle trajectory(const plc::CellConfig& cell, std::size_t n) {
  plc::EncoderCycle e;
  const double t = static_cast<double>(n) * static_cast<double>(cell.cycle.period_us) * 1e-6;
  for (std::size_t k = 0U; k < plc::kJointCount; ++k) {
    const double qd_max = cell.robot.qdot_max_rad_s[k];
    const double qdd_max = cell.robot.qddot_max_rad_s2[k];
    const double lo = cell.robot.q_min_rad[k];
    const double hi = cell.robot.q_max_rad[k];
    const double amp_max = 0.45 * (hi - lo);
    // w from the acceleration bound at the velocity amplitude, A from the velocity.
    double w = qdd_max / qd_max;
    double amp = 0.15 * qd_max / w;
    if (amp > amp_max) {
      amp = amp_max;
      w = 0.15 * qd_max / amp;
    }
    const double phase = 1.7 * static_cast<double>(k);
    const double q = 0.5 * (lo + hi) + amp * std::sin(w * t + phase);
    const double qd = amp * w * std::cos(w * t + phase);
    e.position_urad[k] = static_cast<std::int32_t>(std::lround(q * 1e6));
    e.velocity_mrad_s[k] = static_cast<std::int16_t>(std::lround(qd * 1e3));
  }
  e.counter = static_cast<std::uint8_t>(n);
  e.complete = true;
  return e;
}

struct Run {
  double p50{0.0};
  double p99{0.0};
  double p999{0.0};
  double max{0.0};
  std::uint64_t allocations{0U};
  std::size_t safe{0U};
  std::size_t inputs_ok{0U};
};

double at(const std::vector<double>& sorted, double q) {
  return sorted[static_cast<std::size_t>(q * static_cast<double>(sorted.size() - 1U))];
}

/// @p next(n) gives the cycles to feed; those with prime set are fed untimed.
template <class Core, class Next>
Run measure(Core& core, std::vector<double>& ns, Next&& next) {
  Run r;
  for (std::size_t n = 0U; n < kWarmup; ++n) {
    (void)next(n, core);
  }
  core.reset();
  ns.clear();
  const std::uint64_t before = alloccount::allocations;
  alloccount::counting = true;
  for (std::size_t n = 0U; n < kCycles; ++n) {
    const plc::EncoderCycle e = next(n, core);
    const std::int64_t t0 = now_ns();
    const plc::CoreResult out = core.cycle(e);
    const std::int64_t t1 = now_ns();
    ns.push_back(static_cast<double>(t1 - t0));  // capacity reserved: no allocation
    r.safe += (out.inputs_ok && out.verdict.bits == canp::kVerdictChecks) ? 1U : 0U;
    r.inputs_ok += out.inputs_ok ? 1U : 0U;
  }
  alloccount::counting = false;
  r.allocations = alloccount::allocations - before;
  std::sort(ns.begin(), ns.end());
  r.p50 = at(ns, 0.5);
  r.p99 = at(ns, 0.99);
  r.p999 = at(ns, 0.999);
  r.max = ns.back();
  return r;
}

void print(const char* name, const Run& r) {
  std::printf(
      "%-28s p50 %7.0f  p99 %7.0f  p99.9 %7.0f  max %8.0f ns | allocations %llu"
      " | inputs ok %zu, safe %zu of %zu\n",
      name, r.p50, r.p99, r.p999, r.max, static_cast<unsigned long long>(r.allocations),
      r.inputs_ok, r.safe, kCycles);
}

long vm_kib(const char* key) {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (f == nullptr) {
    return -1;
  }
  char line[256];
  long v = -1;
  const std::size_t n = std::strlen(key);
  while (std::fgets(line, sizeof line, f) != nullptr) {
    if (std::strncmp(line, key, n) == 0) {
      v = std::strtol(line + n + 1, nullptr, 10);
    }
  }
  (void)std::fclose(f);
  return v;
}

/// Which checks the two channels judge differently on the smooth trajectory,
/// and how close to its bound each such cycle is. Untimed: both cores in
/// lockstep on the same cycles. For the distance check only channel A has a
/// value (channel B answers yes/no), so A's margin is what is reported.
void print_disagreements(const plc::CellConfig& cell, plc::CoreA& a, plc::CoreB& b) {
  struct Kind {
    const char* name;
    std::uint8_t bit;
    std::size_t a_only_fails{0U};  ///< A says unsafe, B safe (the safe side wins: trip)
    std::size_t b_only_fails{0U};
    double worst_margin{0.0};  ///< largest |value / bound - 1| among them
  };
  std::array<Kind, 5> kinds{{{"tcp_speed", canp::kVerdictTcp},
                             {"joint_velocity", canp::kVerdictJointVel},
                             {"joint_acceleration", canp::kVerdictJointAcc},
                             {"min_distance", canp::kVerdictRelDist},
                             {"approach_velocity", canp::kVerdictRelVel}}};
  const plc::ChannelLimits& lim = a.limits();
  a.reset();
  b.reset();
  std::size_t cycles_differing = 0U;
  std::size_t inputs_differing = 0U;
  std::size_t run = 0U;  // consecutive differing cycles (the voter's discrepancy timer)
  std::size_t longest_run = 0U;
  std::size_t other_bits = 0U;  // cycles differing in a verdict bit that is none of the five checks
  for (std::size_t n = 0U; n < kCycles; ++n) {
    const plc::EncoderCycle e = trajectory(cell, n);
    const plc::CoreResult ra = a.cycle(e);
    const plc::CoreResult rb = b.cycle(e);
    if (ra.inputs_ok != rb.inputs_ok) {
      ++inputs_differing;
      ++cycles_differing;
      longest_run = std::max(longest_run, ++run);
      continue;
    }
    if (!ra.inputs_ok || ra.verdict.bits == rb.verdict.bits) {
      run = 0U;
      continue;
    }
    ++cycles_differing;
    longest_run = std::max(longest_run, ++run);
    const auto diff = static_cast<std::uint8_t>(ra.verdict.bits ^ rb.verdict.bits);
    other_bits += (diff & static_cast<std::uint8_t>(~canp::kVerdictChecks)) != 0U ? 1U : 0U;
    for (Kind& k : kinds) {
      const bool a_ok = (ra.verdict.bits & k.bit) != 0U;
      const bool b_ok = (rb.verdict.bits & k.bit) != 0U;
      if (a_ok == b_ok) {
        continue;
      }
      (a_ok ? k.b_only_fails : k.a_only_fails) += 1U;
      // Each channel's value over its bound; B has no distance value (NaN).
      const auto share = [&](const plc::ChannelVerdict& v) {
        if (k.bit == canp::kVerdictTcp) {
          return v.tcp_speed_m_s / cell.limits.tcp_speed_max_m_s;
        }
        if (k.bit == canp::kVerdictJointVel) {
          return v.worst_joint_vel_ratio;
        }
        if (k.bit == canp::kVerdictJointAcc) {
          return v.worst_joint_acc_ratio;
        }
        if (k.bit == canp::kVerdictRelDist) {
          return v.min_distance_m / lim.min_distance_m;
        }
        return v.max_approach_m_s / lim.max_rel_velocity_m_s;
      };
      for (const double x : {share(ra.verdict), share(rb.verdict)}) {
        if (std::isfinite(x)) {
          k.worst_margin = std::max(k.worst_margin, std::fabs(x - 1.0));
        }
      }
    }
  }
  std::printf(
      "A/B agreement on the smooth trajectory (%zu cycles, untimed): %zu cycles differ"
      " (%zu in inputs_ok); longest run %zu cycles (discrepancy fault after %u us = %u cycles)\n",
      kCycles, cycles_differing, inputs_differing, longest_run, cell.cycle.discrepancy_us,
      cell.cycle.discrepancy_us / cell.cycle.period_us);
  std::printf("  cycles differing in a bit other than the five checks: %zu\n", other_bits);
  for (const Kind& k : kinds) {
    if (k.a_only_fails + k.b_only_fails == 0U) {
      continue;
    }
    std::printf("  %-19s only A fails %zu, only B fails %zu; all within %.4f %% of the bound\n",
                k.name, k.a_only_fails, k.b_only_fails, 100.0 * k.worst_margin);
  }
}

constexpr const char* kUsage =
    "Usage: worst_case\n"
    "Worst-case cycle times of both channels on the shipped cell: pinned to\n"
    "core 1, memory locked, warmed up, then 1,000,000 full cycles per channel\n"
    "(input stage included) on a smooth trajectory and on the pool of states of\n"
    "all regimes, each timed by CLOCK_MONOTONIC; heap allocations during the\n"
    "timed cycles counted; the channels' disagreements on the trajectory and\n"
    "their state sizes. Reported on stdout, never asserted.\n"
    "\n"
    "Options:\n"
    "  -h, --help    print this text and exit\n"
    "\n"
    "Exit status: 0 after the report; 1 when a channel refuses the shipped cell;\n"
    "2 for a bad command line.\n";

constexpr option kOptions[] = {
    {"help", no_argument, nullptr, 'h'},
    {nullptr, 0, nullptr, 0},
};

constexpr plc::cli::Program kProgram{"worst_case", kUsage, "-:h", kOptions};

}  // namespace

int main(int argc, char** argv) {
  const int parsed = plc::cli::parse(kProgram, argc, argv, [](int /*c*/, const char* arg) {
    return plc::cli::unexpected(kProgram, arg);
  });
  if (parsed != plc::cli::kProceed) {
    return parsed;
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(kCore, &set);
  const bool pinned = sched_setaffinity(0, sizeof set, &set) == 0;
  const plc::CellConfig& cell = testcells::shipped();
  const bench::Pool pool = bench::make_pool(cell, bench::kPoolSeed);
  static plc::CoreA a;
  static plc::CoreB b;
  if (!a.init(cell) || !b.init(cell)) {
    std::fprintf(stderr, "worst_case: a channel refused the shipped cell\n");
    return 1;
  }
  std::vector<double> ns;
  ns.reserve(kCycles);
  // Lock after the big allocations, so the timed cycles take no page fault.
  const bool locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
  std::printf(
      "pinned to core %d: %s; mlockall: %s; %zu warm-up cycles, %zu timed, CLOCK_MONOTONIC\n",
      kCore, pinned ? "yes" : "NO", locked ? "yes" : "NO", kWarmup, kCycles);

  const auto smooth = [&cell](std::size_t n, plc::ChannelCore&) { return trajectory(cell, n); };
  // The pool: each state primed by its two preceding cycles after a reset
  // (untimed), then its own cycle timed; the pool is passed ~100 times.
  const auto pooled = [&pool](std::size_t n, plc::ChannelCore& core) {
    const bench::PoolState& p = pool.states[n % pool.states.size()];
    core.reset();
    (void)core.cycle(p.prime[0]);
    (void)core.cycle(p.prime[1]);
    return p.cycle;
  };
  print("A, smooth trajectory", measure(a, ns, smooth));
  print("B, smooth trajectory", measure(b, ns, smooth));
  print("A, pool (all regimes)", measure(a, ns, pooled));
  print("B, pool (all regimes)", measure(b, ns, pooled));

  print_disagreements(cell, a, b);
  std::printf("state sizes: CoreA %zu B (cha::ChannelA %zu), CoreB %zu B (chb::ChannelB %zu)\n",
              sizeof(plc::CoreA), sizeof(cha::ChannelA), sizeof(plc::CoreB), sizeof(chb::ChannelB));
  std::printf("this harness: VmRSS %ld KiB, VmLck %ld KiB\n", vm_kib("VmRSS:"), vm_kib("VmLck:"));
  return 0;
}
