/**
 * @file bench_channels.cpp
 * @brief Per-stage timings of both channels on one fixed-seed pool of
 * states (tests/bench/bench_pool.hpp), with KDL and FCL as peers on the same
 * states doing the same work. Every call is timed on its own (TSC, fenced,
 * empty-measurement cost subtracted): Google Benchmark's Time column is the
 * mean of those (manual time), p50_ns and p99_ns the per-call quantiles.
 * Performance is reported, never asserted.
 */
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <fcl/geometry/shape/capsule.h>
#include <fcl/narrowphase/distance.h>
#include <Eigen/Geometry>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>

#include "can_protocol/icd.hpp"
#include "can_protocol/srdo_router.hpp"
#include "channel_a/checks.hpp"
#include "channel_a/kinematics.hpp"
#include "channel_a/segment_distance.hpp"
#include "channel_b/chain.hpp"
#include "channel_b/proximity.hpp"
#include "firmware/adapt/channel_adapters.hpp"
#include "firmware/adapt/channel_cores.hpp"
#include "tests/bench/bench_pool.hpp"
#include "tests/bench/bench_timing.hpp"
#include "tests/support/cells.hpp"

namespace {

using bench::kPoolSize;

/// Each benchmark sees every pool state this many times.
constexpr std::size_t kPasses = 10U;
constexpr std::size_t kIterations = kPasses * kPoolSize;
constexpr std::size_t kMonitoredMax = 7U;
/// Same as the channels' own (checks.cpp, monitor.cpp): below this there is no direction.
constexpr double kOnAxisA_m = 1e-12;
constexpr chb::real kOnAxisB_m = 1e-12L;

struct Stat {
  double mean_ns{0.0};
  double p50_ns{0.0};
  double p99_ns{0.0};
};

/// Everything derived from the pool before any timing starts.
struct Fixture {
  bench::Pool pool;
  cha::Params pa{};
  chb::Config pb{};
  cha::Checker checker{};
  chb::Monitor monitor{};
  std::vector<std::size_t> monitored;  // capsule indices 0..6
  // Channel A's frames and operator axis per state.
  std::vector<cha::Frames> frames_a;
  std::vector<cha::JointVector> q_a;
  std::vector<cha::JointVector> qd_a;
  std::vector<std::array<Eigen::Vector3d, 2>> axis_a;
  // Channel B's chain, point velocities and operator per state.
  std::vector<chb::Joints> q_b;
  std::vector<chb::Joints> qd_b;
  std::vector<chb::Chain> chain_b;
  std::vector<std::array<chb::Vec3, chb::kEndPoints>> vel_b;
  std::vector<chb::Capsule> person_b;
  chb::Vec3 handle_dummy{};
  std::vector<chb::Vec3> handle_b;
  // FCL: the same capsules as fcl::Capsule with a pose (built before timing,
  // which spares FCL the conversion from end-points).
  std::vector<std::array<fcl::Transform3d, kMonitoredMax>> tf_link;
  std::vector<std::array<fcl::Capsuled, kMonitoredMax>> cap_link;
  std::vector<fcl::Transform3d> tf_person;
  fcl::Capsuled cap_person{0.1, 1.0};
  // Field-bus frames of one cycle per state (counter = index mod 256).
  std::vector<std::array<hal::CanFrame, 14>> frames_bus;
  double dmin_a{0.0};
  chb::real dmin_b{0.0L};
  double vmax_a{0.0};
  chb::real vmax_b{0.0L};
  bench::TickClock clock{};
};

Fixture& fx() {
  static Fixture f;
  return f;
}

std::map<std::string, Stat>& results() {
  static std::map<std::string, Stat> r;
  return r;
}

/// Time @p op(state index) once per iteration; record mean, p50 and p99.
template <class Op>
void run_timed(benchmark::State& st, const std::string& key, Op&& op) {
  Fixture& f = fx();
  std::vector<double> ns;
  ns.reserve(kIterations + 16U);
  std::size_t i = 0U;
  double sum = 0.0;
  for (auto _ : st) {
    const std::size_t s = i % kPoolSize;
    const std::uint64_t t0 = bench::ticks();
    op(s);
    const std::uint64_t t1 = bench::ticks();
    const double v = std::max(
        0.0, (static_cast<double>(t1 - t0) - f.clock.overhead_ticks) * f.clock.ns_per_tick);
    st.SetIterationTime(v * 1e-9);
    if (ns.size() < kIterations + 16U) {
      ns.push_back(v);
    }
    sum += v;
    ++i;
  }
  Stat s;
  s.mean_ns = i > 0U ? sum / static_cast<double>(i) : 0.0;
  s.p50_ns = bench::quantile(ns, 0.50);
  s.p99_ns = bench::quantile(ns, 0.99);
  st.counters["p50_ns"] = s.p50_ns;
  st.counters["p99_ns"] = s.p99_ns;
  results()[key] = s;
}

KDL::Chain kdl_chain(const plc::RobotConfig& robot) {
  // As sim/plant_kinematics.cpp: RotZ joint, then Frame::DH; the tool is a
  // fixed seventh segment.
  KDL::Chain c;
  for (const plc::DhRow& row : robot.dh) {
    c.addSegment(
        KDL::Segment(KDL::Joint(KDL::Joint::RotZ),
                     KDL::Frame::DH(row.a_m, row.alpha_rad, row.d_m, row.theta_offset_rad)));
  }
  c.addSegment(
      KDL::Segment(KDL::Joint(KDL::Joint::None),
                   KDL::Frame(KDL::Vector(robot.tool_m[0], robot.tool_m[1], robot.tool_m[2]))));
  return c;
}

fcl::Transform3d capsule_pose(const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                              double& length) {
  const Eigen::Vector3d d = to - from;
  length = d.norm();
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.translation() = 0.5 * (from + to);
  if (length > 0.0) {
    tf.linear() =
        Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), d / length).toRotationMatrix();
  }
  return tf;
}

void build_fixture() {
  Fixture& f = fx();
  const plc::CellConfig& cell = testcells::shipped();
  f.pool = bench::make_pool(cell, bench::kPoolSeed);
  f.pa = plc::to_channel_a(cell);
  f.pb = plc::to_channel_b(cell);
  (void)f.checker.init(f.pa);
  (void)f.monitor.configure(f.pb);
  f.dmin_a = f.checker.limits().min_distance_m;
  f.vmax_a = f.checker.limits().max_rel_velocity_m_s;
  f.dmin_b = f.monitor.bounds().min_distance_m;
  f.vmax_b = f.monitor.bounds().max_approach_m_s;
  for (std::size_t k = 0U; k < cha::kCapsules; ++k) {
    if (f.pa.monitored[k]) {
      f.monitored.push_back(k);
    }
  }
  const std::size_t n = f.pool.states.size();
  f.frames_a.resize(n);
  f.q_a.resize(n);
  f.qd_a.resize(n);
  f.axis_a.resize(n);
  f.q_b.resize(n);
  f.qd_b.resize(n);
  f.chain_b.resize(n);
  f.vel_b.resize(n);
  f.person_b.resize(n);
  f.handle_b.resize(n);
  f.tf_link.resize(n);
  f.cap_link.resize(n, {fcl::Capsuled{0.1, 1.0}, fcl::Capsuled{0.1, 1.0}, fcl::Capsuled{0.1, 1.0},
                        fcl::Capsuled{0.1, 1.0}, fcl::Capsuled{0.1, 1.0}, fcl::Capsuled{0.1, 1.0},
                        fcl::Capsuled{0.1, 1.0}});
  f.tf_person.resize(n);
  f.frames_bus.resize(n);
  f.cap_person = fcl::Capsuled{f.pa.operator_radius_m, f.pa.operator_height_m};
  for (std::size_t s = 0U; s < n; ++s) {
    const bench::PoolState& p = f.pool.states[s];
    for (std::size_t k = 0U; k < cha::kJoints; ++k) {
      const auto i = static_cast<Eigen::Index>(k);
      f.q_a[s](i) = p.q_rad[k];
      f.qd_a[s](i) = p.qd_rad_s[k];
      f.q_b[s][k] = static_cast<chb::real>(p.q_rad[k]);
      f.qd_b[s][k] = static_cast<chb::real>(p.qd_rad_s[k]);
    }
    // Channel A's operator axis, as checks.cpp forms it.
    cha::forward_kinematics(f.pa, f.q_a[s], f.frames_a[s]);
    const cha::Frames& fa = f.frames_a[s];
    const Eigen::Vector3d off{f.pa.handle_offset_m[0], f.pa.handle_offset_m[1],
                              f.pa.handle_offset_m[2]};
    const Eigen::Vector3d handle =
        f.pa.handle_frame == cha::HandleFrame::kFlange
            ? Eigen::Vector3d{fa.point[cha::kJoints] + fa.flange_rotation * off}
            : Eigen::Vector3d{fa.point[cha::kJoints] + off};
    f.axis_a[s] = {Eigen::Vector3d{handle.x(), handle.y(), 0.0},
                   Eigen::Vector3d{handle.x(), handle.y(), f.pa.operator_height_m}};
    // Channel B's chain and operator, as monitor.cpp forms them.
    chb::solve_chain(f.pb, f.q_b[s], f.chain_b[s]);
    chb::propagate_velocities(f.chain_b[s], f.qd_b[s], f.vel_b[s]);
    const chb::Human& h = f.pb.human;
    const chb::Vec3 flange = f.chain_b[s].end_point[chb::kAxes];
    const chb::Vec3 hb = h.offset_in_world ? flange + h.handle_offset_m
                                           : flange + chb::rotate(f.chain_b[s].attitude[chb::kAxes],
                                                                  h.handle_offset_m);
    f.handle_b[s] = hb;
    f.person_b[s] =
        chb::Capsule{chb::Vec3{hb.x, hb.y, 0.0L}, chb::Vec3{hb.x, hb.y, h.height_m}, h.radius_m};
    // FCL capsules on channel A's end-points (double, like FCL).
    for (const std::size_t k : f.monitored) {
      double len = 0.0;
      f.tf_link[s][k] = capsule_pose(fa.point[k], fa.point[k + 1U], len);
      f.cap_link[s][k] = fcl::Capsuled{f.pa.capsule_radius_m[k], len};
    }
    double len = 0.0;
    f.tf_person[s] = capsule_pose(f.axis_a[s][0], f.axis_a[s][1], len);
    // The cycle's 14 frames: six encoder pairs, the handle pair.
    const auto counter = static_cast<std::uint8_t>(s);
    for (std::size_t axis = 1U; axis <= 6U; ++axis) {
      canp::FramePair pair;
      (void)canp::encode_encoder(axis,
                                 canp::EncoderSample{p.cycle.position_urad[axis - 1U],
                                                     p.cycle.velocity_mrad_s[axis - 1U], counter},
                                 pair);
      f.frames_bus[s][2U * (axis - 1U)] = pair.normal;
      f.frames_bus[s][2U * (axis - 1U) + 1U] = pair.inverted;
    }
    canp::FramePair hp;
    canp::encode_handle(canp::HandleSample{canp::Enabling::kEnabled, true, false, counter}, hp);
    f.frames_bus[s][12] = hp.normal;
    f.frames_bus[s][13] = hp.inverted;
  }
  f.clock = bench::calibrate();
}

// ------------------------------------------------------------ decode
void BM_decode_14_frames(benchmark::State& st) {
  Fixture& f = fx();
  const plc::CellConfig& cell = testcells::shipped();
  static canp::SrdoRouter router;
  router = canp::SrdoRouter{};
  (void)canp::add_plc_inputs(router, cell.cycle.srvt_us, cell.cycle.sct_us, 0U);
  std::uint64_t t_us = 1000U;
  std::uint32_t accepted = 0U;
  run_timed(st, "decode", [&](std::size_t s) {
    // Route the 14 frames (pair checks: COB-ID, DLC, inversion, CRC,
    // counter, SRVT, SCT), then decode the accepted payloads into the cycle.
    plc::EncoderCycle out;
    canp::HandleSample handle;
    std::uint64_t at = t_us;
    for (const hal::CanFrame& frame : f.frames_bus[s]) {
      const canp::RoutedEvent ev = router.on_frame(frame, at);
      at += 10U;
      if (ev.event.kind != canp::PairEvent::Kind::kAccepted) {
        continue;
      }
      ++accepted;
      if (ev.index < canp::kAxisCount) {
        const canp::EncoderSample e = canp::decode_encoder(ev.event.payload.data());
        out.position_urad[ev.index] = e.position_urad;
        out.velocity_mrad_s[ev.index] = e.velocity_mrad_s;
        out.counter = e.counter;
      } else if (ev.index == canp::kHandleSrdoIndex) {
        if (const auto h = canp::decode_handle(ev.event.payload.data())) {
          handle = h.value();
        }
      }
    }
    out.complete = true;
    benchmark::DoNotOptimize(out);
    benchmark::DoNotOptimize(handle);
    t_us += f.pa.period_us;
  });
  st.counters["accepted_pairs_per_cycle"] =
      static_cast<double>(accepted) / static_cast<double>(st.iterations());
}

// ------------------------------------------------------------ kinematics
// Same outputs on every side: the eight end-points and their velocities.
void BM_kinematics_A(benchmark::State& st) {
  Fixture& f = fx();
  run_timed(st, "kin_A", [&](std::size_t s) {
    cha::Frames fr;
    cha::forward_kinematics(f.pa, f.q_a[s], fr);
    std::array<Eigen::Vector3d, cha::kPoints> v;
    for (std::size_t i = 0U; i < cha::kPoints; ++i) {
      v[i] = cha::point_jacobian(fr, i) * f.qd_a[s];
    }
    benchmark::DoNotOptimize(fr);
    benchmark::DoNotOptimize(v);
  });
}

void BM_kinematics_B(benchmark::State& st) {
  Fixture& f = fx();
  run_timed(st, "kin_B", [&](std::size_t s) {
    chb::Chain c;
    chb::solve_chain(f.pb, f.q_b[s], c);
    std::array<chb::Vec3, chb::kEndPoints> v{};
    chb::propagate_velocities(c, f.qd_b[s], v);
    benchmark::DoNotOptimize(c);
    benchmark::DoNotOptimize(v);
  });
}

void BM_kinematics_KDL(benchmark::State& st) {
  Fixture& f = fx();
  const KDL::Chain chain = kdl_chain(testcells::shipped().robot);
  KDL::ChainFkSolverPos_recursive fk{chain};
  KDL::ChainJntToJacSolver jac{chain};
  KDL::JntArray q{6};
  KDL::Jacobian j{6};
  std::vector<KDL::Frame> frames(chain.getNrOfSegments());
  run_timed(st, "kin_KDL", [&](std::size_t s) {
    for (unsigned k = 0U; k < 6U; ++k) {
      q(k) = f.q_a[s](k);
    }
    // All segment frames in one recursive pass, then the Jacobian of each
    // end-point P_1..P_7 (P_0, the base, is at rest) times the joint rates.
    (void)fk.JntToCart(q, frames);
    std::array<Eigen::Vector3d, cha::kPoints> v;
    v[0].setZero();
    for (int i = 1; i <= 7; ++i) {
      (void)jac.JntToJac(q, j, i);
      v[static_cast<std::size_t>(i)] = j.data.topRows<3>() * f.qd_a[s];
    }
    benchmark::DoNotOptimize(frames.data());
    benchmark::DoNotOptimize(v);
  });
}

// ------------------------------------------------------------ distance
// One state's distance check: every monitored capsule against the operator.
void BM_distance_A(benchmark::State& st) {
  Fixture& f = fx();
  run_timed(st, "dist_A", [&](std::size_t s) {
    const cha::Frames& fr = f.frames_a[s];
    bool ok = true;
    for (const std::size_t k : f.monitored) {
      const double d = cha::closest_segment_segment(fr.point[k], fr.point[k + 1U], f.axis_a[s][0],
                                                    f.axis_a[s][1])
                           .distance_m -
                       f.pa.capsule_radius_m[k] - f.pa.operator_radius_m;
      ok = ok && d >= f.dmin_a;
    }
    benchmark::DoNotOptimize(ok);
  });
}

void BM_distance_B(benchmark::State& st) {
  Fixture& f = fx();
  run_timed(st, "dist_B", [&](std::size_t s) {
    const chb::Chain& c = f.chain_b[s];
    bool ok = true;
    for (const std::size_t k : f.monitored) {
      const chb::Capsule link{c.end_point[k], c.end_point[k + 1U], f.pb.link_radius_m[k]};
      ok = chb::capsules_within(link, f.person_b[s], f.dmin_b) == chb::Proximity::kClear && ok;
    }
    benchmark::DoNotOptimize(ok);
  });
}

void BM_distance_FCL(benchmark::State& st) {
  Fixture& f = fx();
  fcl::DistanceRequestd request;
  fcl::DistanceResultd result;
  run_timed(st, "dist_FCL", [&](std::size_t s) {
    bool ok = true;
    for (const std::size_t k : f.monitored) {
      result.clear();
      const double d = fcl::distance(&f.cap_link[s][k], f.tf_link[s][k], &f.cap_person,
                                     f.tf_person[s], request, result);
      ok = ok && d >= f.dmin_a;
    }
    benchmark::DoNotOptimize(ok);
  });
}

// ------------------------------------------------------------ approach velocity
// As checks.cpp: the point's velocity through its positional Jacobian.
void BM_approach_A(benchmark::State& st) {
  Fixture& f = fx();
  std::uint32_t points = 0U;
  for (const std::size_t k : f.monitored) {
    points |= (1U << k) | (1U << (k + 1U));
  }
  run_timed(st, "approach_A", [&](std::size_t s) {
    const cha::Frames& fr = f.frames_a[s];
    bool ok = true;
    for (std::size_t i = 0U; i < cha::kPoints; ++i) {
      if ((points & (1U << i)) == 0U) {
        continue;
      }
      const Eigen::Vector3d towards =
          cha::closest_point_on_segment(fr.point[i], f.axis_a[s][0], f.axis_a[s][1]) - fr.point[i];
      const double gap = towards.norm();
      if (gap < kOnAxisA_m) {
        continue;
      }
      const Eigen::Vector3d v = cha::point_jacobian(fr, i) * f.qd_a[s];
      ok = ok && v.dot(towards) / gap <= f.vmax_a;
    }
    benchmark::DoNotOptimize(ok);
  });
}

// As monitor.cpp: velocities come from the propagation (part of kin_B).
void BM_approach_B(benchmark::State& st) {
  Fixture& f = fx();
  std::uint32_t points = 0U;
  for (const std::size_t k : f.monitored) {
    points |= (1U << k) | (1U << (k + 1U));
  }
  const chb::real height = f.pb.human.height_m;
  run_timed(st, "approach_B", [&](std::size_t s) {
    const chb::Chain& c = f.chain_b[s];
    const chb::Vec3 h = f.handle_b[s];
    bool ok = true;
    for (std::size_t i = 0U; i < chb::kEndPoints; ++i) {
      if ((points & (1U << i)) == 0U) {
        continue;
      }
      const chb::Vec3 p = c.end_point[i];
      const chb::real z = p.z < 0.0L ? 0.0L : (p.z > height ? height : p.z);
      const chb::Vec3 towards = chb::Vec3{h.x, h.y, z} - p;
      const chb::real gap = chb::norm(towards);
      if (gap < kOnAxisB_m) {
        continue;
      }
      ok = ok && chb::dot(f.vel_b[s][i], towards) / gap <= f.vmax_b;
    }
    benchmark::DoNotOptimize(ok);
  });
}

// ------------------------------------------------------------ full cycle
// After a reset, two priming cycles give the input stage its history; the
// third consecutive cycle (the state judged) is the one timed.
template <class Core>
void full_cycle(benchmark::State& st, const char* key) {
  Fixture& f = fx();
  static Core core;
  (void)core.init(testcells::shipped());
  std::uint32_t safe = 0U;
  std::uint32_t inputs_ok = 0U;
  std::size_t i = 0U;
  std::vector<double> ns;
  ns.reserve(kIterations);
  double sum = 0.0;
  for (auto _ : st) {
    const bench::PoolState& p = f.pool.states[i % kPoolSize];
    core.reset();
    benchmark::DoNotOptimize(core.cycle(p.prime[0]));
    benchmark::DoNotOptimize(core.cycle(p.prime[1]));
    const std::uint64_t t0 = bench::ticks();
    const plc::CoreResult r = core.cycle(p.cycle);
    const std::uint64_t t1 = bench::ticks();
    benchmark::DoNotOptimize(r);
    const double v = std::max(
        0.0, (static_cast<double>(t1 - t0) - f.clock.overhead_ticks) * f.clock.ns_per_tick);
    st.SetIterationTime(v * 1e-9);
    if (ns.size() < kIterations) {
      ns.push_back(v);
    }
    sum += v;
    safe += (r.inputs_ok && r.verdict.bits == canp::kVerdictChecks) ? 1U : 0U;
    inputs_ok += r.inputs_ok ? 1U : 0U;
    ++i;
  }
  Stat s;
  s.mean_ns = sum / static_cast<double>(i);
  s.p50_ns = bench::quantile(ns, 0.50);
  s.p99_ns = bench::quantile(ns, 0.99);
  st.counters["p50_ns"] = s.p50_ns;
  st.counters["p99_ns"] = s.p99_ns;
  st.counters["inputs_ok_share"] = static_cast<double>(inputs_ok) / static_cast<double>(i);
  st.counters["safe_share"] = static_cast<double>(safe) / static_cast<double>(i);
  results()[key] = s;
}

void BM_cycle_A(benchmark::State& st) {
  full_cycle<plc::CoreA>(st, "cycle_A");
}
void BM_cycle_B(benchmark::State& st) {
  full_cycle<plc::CoreB>(st, "cycle_B");
}

/// The three distance answers on the same capsule pairs must agree (a
/// comparison of speed is meaningless otherwise); MPR's 1e-9 m tolerance and
/// long double may flip pairs that sit on the margin itself.
void print_agreement() {
  Fixture& f = fx();
  std::size_t pairs = 0U;
  std::size_t a_fcl = 0U;
  std::size_t a_b = 0U;
  std::array<std::size_t, 4> settled_by{};  // channel B: input check, boxes, ends, search
  fcl::DistanceRequestd request;
  fcl::DistanceResultd result;
  for (std::size_t s = 0U; s < f.pool.states.size(); ++s) {
    const cha::Frames& fr = f.frames_a[s];
    const chb::Chain& c = f.chain_b[s];
    for (const std::size_t k : f.monitored) {
      const double da = cha::closest_segment_segment(fr.point[k], fr.point[k + 1U], f.axis_a[s][0],
                                                     f.axis_a[s][1])
                            .distance_m -
                        f.pa.capsule_radius_m[k] - f.pa.operator_radius_m;
      result.clear();
      const double df = fcl::distance(&f.cap_link[s][k], f.tf_link[s][k], &f.cap_person,
                                      f.tf_person[s], request, result);
      const chb::Capsule link{c.end_point[k], c.end_point[k + 1U], f.pb.link_radius_m[k]};
      chb::SettledBy by = chb::SettledBy::kInput;
      const bool clear_b =
          chb::capsules_within(link, f.person_b[s], f.dmin_b, &by) == chb::Proximity::kClear;
      ++settled_by[static_cast<std::size_t>(by)];
      ++pairs;
      a_fcl += ((da >= f.dmin_a) == (df >= f.dmin_a)) ? 1U : 0U;
      a_b += ((da >= f.dmin_a) == clear_b) ? 1U : 0U;
    }
  }
  std::printf("distance answers on %zu capsule pairs: A = FCL on %zu, A = B on %zu\n", pairs, a_fcl,
              a_b);
  std::printf(
      "channel B settled them by: input check %zu, bounding boxes %zu, segment ends %zu, MPR "
      "search %zu\n",
      settled_by[0], settled_by[1], settled_by[2], settled_by[3]);
}

void print_summary() {
  std::map<std::string, Stat>& r = results();
  const auto ratio = [&](const char* peer, const char* own) {
    return r[own].p50_ns > 0.0 ? r[peer].p50_ns / r[own].p50_ns : 0.0;
  };
  std::printf("\n== summary (ns per call; %zu states x %zu passes) ==\n", kPoolSize, kPasses);
  std::printf("%-12s %10s %10s %10s\n", "stage", "mean", "p50", "p99");
  for (const auto& [name, s] : r) {
    std::printf("%-12s %10.1f %10.1f %10.1f\n", name.c_str(), s.mean_ns, s.p50_ns, s.p99_ns);
  }
  std::printf("ratios of medians (peer / channel; > 1: the channel is faster)\n");
  std::printf("  KDL kinematics / A kinematics : %.2f\n", ratio("kin_KDL", "kin_A"));
  std::printf("  KDL kinematics / B kinematics : %.2f\n", ratio("kin_KDL", "kin_B"));
  std::printf("  FCL distance   / A distance   : %.2f\n", ratio("dist_FCL", "dist_A"));
  std::printf("  FCL distance   / B distance   : %.2f\n", ratio("dist_FCL", "dist_B"));
  const auto goal = [](const char* what, bool met, double value, const char* limit) {
    std::printf("  goal %-36s %-7s (%.1f; %s)\n", what, met ? "MET" : "NOT MET", value, limit);
  };
  std::printf("goals\n");
  goal("channel A full cycle median", r["cycle_A"].p50_ns <= 2000.0, r["cycle_A"].p50_ns,
       "<= 2000 ns");
  goal("channel B full cycle median", r["cycle_B"].p50_ns <= 10000.0, r["cycle_B"].p50_ns,
       "<= 10000 ns");
  goal("A kinematics faster than KDL", ratio("kin_KDL", "kin_A") > 1.0, ratio("kin_KDL", "kin_A"),
       "ratio > 1");
  goal("B kinematics faster than KDL", ratio("kin_KDL", "kin_B") > 1.0, ratio("kin_KDL", "kin_B"),
       "ratio > 1");
  goal("A distance check faster than FCL", ratio("dist_FCL", "dist_A") > 1.0,
       ratio("dist_FCL", "dist_A"), "ratio > 1");
  goal("B distance check faster than FCL", ratio("dist_FCL", "dist_B") > 1.0,
       ratio("dist_FCL", "dist_B"), "ratio > 1");
}

}  // namespace

BENCHMARK(BM_decode_14_frames)->Iterations(kIterations)->UseManualTime();
BENCHMARK(BM_kinematics_A)->Iterations(kIterations)->UseManualTime();
BENCHMARK(BM_kinematics_B)->Iterations(kIterations)->UseManualTime();
BENCHMARK(BM_kinematics_KDL)->Iterations(kIterations)->UseManualTime();
BENCHMARK(BM_distance_A)->Iterations(kIterations)->UseManualTime();
BENCHMARK(BM_distance_B)->Iterations(kIterations)->UseManualTime();
BENCHMARK(BM_distance_FCL)->Iterations(kIterations)->UseManualTime();
BENCHMARK(BM_approach_A)->Iterations(kIterations)->UseManualTime();
BENCHMARK(BM_approach_B)->Iterations(kIterations)->UseManualTime();
BENCHMARK(BM_cycle_A)->Iterations(kIterations)->UseManualTime();
BENCHMARK(BM_cycle_B)->Iterations(kIterations)->UseManualTime();

int main(int argc, char** argv) {
  build_fixture();
  const bench::Pool& p = fx().pool;
  std::printf("pool: %zu states, seed %u, %zu attempts;", p.states.size(), bench::kPoolSeed,
              p.attempts);
  for (std::size_t r = 0U; r < bench::kRegimes; ++r) {
    std::printf(" %s %zu", bench::regime_name(static_cast<bench::Regime>(r)), p.count[r]);
  }
  std::printf("\nTSC: %.4f ns/tick, empty measurement %.0f ticks (subtracted)\n",
              fx().clock.ns_per_tick, fx().clock.overhead_ticks);
  print_agreement();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  print_summary();
  return 0;
}
