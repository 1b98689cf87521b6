/**
 * @file simulation.hpp
 * @brief The simulation loop's state, shared by the files that implement it:
 * runner.cpp (set-up, the cycle loop, the plant's motion, the frames sent),
 * phases.cpp (the phases and the command they give) and observer.cpp (what
 * the simulator sees of the PLC, its own checks, the outcome). Internal to
 * the simulator: run_fast and run_realtime (runner.hpp) are its interface.
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

#include "can_protocol/icd.hpp"
#include "firmware/config/cell_config.hpp"
#include "firmware/tools/bus_log_file.hpp"
#include "firmware/tools/sto_drive.hpp"
#include "hal/can_frame.hpp"
#include "sim/admittance.hpp"
#include "sim/brake.hpp"
#include "sim/bus_links.hpp"
#include "sim/plant_checks.hpp"
#include "sim/plant_kinematics.hpp"
#include "sim/program.hpp"
#include "sim/runner.hpp"
#include "sim/scenario.hpp"
#include "sim/vec3.hpp"

namespace sim::detail {

/// The STO pair's state bytes (ICD SRDO 1, byte 1) the simulator reads.
constexpr std::uint8_t kRun = canp::state_byte(canp::PlcState::kRun);
constexpr std::uint8_t kTripped = canp::state_byte(canp::PlcState::kTripped);
constexpr std::uint8_t kFault = canp::state_byte(canp::PlcState::kFault);
constexpr std::uint8_t kStartup = canp::state_byte(canp::PlcState::kStartup);

inline constexpr std::uint32_t kRing = 256U;  ///< cycles remembered (the counter's period)

// Candidates for a trip's cause, in the voter's order (firmware/voter/voter.cpp).
enum Cause : std::size_t {
  kCauseEstop = 0U,
  kCauseInputs,
  kCauseTcp,
  kCauseJvel,
  kCauseJacc,
  kCauseDist,
  kCauseRelVel,
  kCauseCount
};

/// What the simulator remembers of one cycle (a ring of kRing cycles).
struct CycleInfo {
  bool valid{false};
  std::uint32_t cycle{0U};
  double t_s{0.0};
  std::array<bool, kCauseCount> failed{};
  std::array<double, kCauseCount> value{};
  std::array<double, kCauseCount> bound{};
  canp::Enabling enabling{canp::Enabling::kEnabled};
};

/// The state of the phase that runs.
struct PhaseRun {
  std::size_t index{0U};
  double start_s{0.0};
  bool started{false};  ///< its motion has begun (first cycle with torque)
  double motion_start_s{0.0};
  bool done{false};
  StrokePath path;
  Joints prof_v{};
  Joints prof_a{};
  Joints move_from{};
  Joints move_to{};
  double move_s{0.0};
  bool approached{false};  ///< playback: at the program's start
  ProgramPlayer player;
};

/// One run of a scenario over a bus link: the plant, the phases, what is observed.
class Simulation {
 public:
  Simulation(const plc::CellConfig& cell, const Scenario& sc, const RunOptions& opt, BusLink& link,
             std::string iface)
      : cell_{cell}, sc_{sc}, opt_{opt}, link_{link}, iface_{std::move(iface)} {}

  RunResult run();

 private:
  bool set_up(std::string& error);
  void take_frames();
  void on_sto_pair(const canp::StoSeen& pair);
  void step_plant(std::uint64_t t0_us, std::uint64_t t1_us, const canp::TorqueChanges& ch);
  void advance_phases(double t_s, bool went_off);
  void begin_phase(std::size_t index, double t_s);
  [[nodiscard]] const Phase& phase() const { return sc_.phases[run_.index]; }
  [[nodiscard]] bool in_tail() const { return run_.index >= sc_.phases.size(); }
  void send_cycle(std::uint64_t t_us, const canp::HandleSample& h,
                  const std::array<canp::EncoderSample, kJoints>& enc);
  void evaluate(double t_s, const std::array<canp::EncoderSample, kJoints>& enc,
                canp::Enabling enabling, bool estop_healthy);
  void command(double t_s);
  void hold_command();
  [[nodiscard]] Joints move_time_scaled(const Joints& from, const Joints& to, double fraction,
                                        double& duration_s) const;
  void attribute_trip(std::uint32_t trip_cycle);
  void write_row(double t_s, const CheckValues& v);
  void log_frame(const hal::CanFrame& f, std::uint64_t log_us);
  /// RunOptions::record_link_path: the log, and a listener on the link.
  bool open_link_log(std::string& error);
  void log_link_frames();

  const plc::CellConfig& cell_;
  const Scenario& sc_;
  const RunOptions& opt_;
  BusLink& link_;
  std::string iface_;
  RunResult out_{};

  PlantKinematics kin_;
  SimLimits limits_{};
  Brakes brakes_;
  canp::StoDrive drive_;
  AdmittanceController adm_;
  double period_s_{0.0};
  std::uint64_t period_us_{0U};
  std::uint64_t t0_us_{0U};

  // The plant.
  Joints q_{};
  Joints qd_{};
  Joints qd_cmd_{};
  bool direct_{false};  ///< the command sets the state (position-controlled motion)
  Joints q_direct_{};
  bool torque_{false};

  // Phases.
  PhaseRun run_{};
  double tail_start_s_{0.0};
  canp::Enabling last_enabling_{canp::Enabling::kEnabled};
  bool last_estop_healthy_{true};
  Program file_program_{};
  const Program* playing_{nullptr};

  // Samples and what was seen.
  std::uint32_t cycle_{0U};
  std::uint8_t counter_{0U};
  bool have_prev_sample_{false};
  std::array<canp::EncoderSample, kJoints> prev_sample_{};
  std::array<std::uint32_t, kRing> cycle_of_counter_{};
  std::array<bool, kRing> counter_sent_{};
  std::array<CycleInfo, kRing> ring_{};
  std::uint32_t accepted_seen_{0U};
  std::uint8_t prev_state_{kStartup};
  std::uint8_t prev_command_{canp::kSafeTorqueOff};
  std::uint32_t segment_start_cycle_{0U};
  bool event_pending_stop_{false};  ///< waiting for standstill after the first trip / torque off
  double event_time_s_{0.0};
  bool first_event_seen_{false};
  bool min_max_init_{false};

  struct FileCloser {
    void operator()(std::FILE* f) const { (void)std::fclose(f); }
  };
  std::unique_ptr<std::FILE, FileCloser> csv_{};
  canp::LogWriter log_;
  bool log_open_{false};
  bool log_ok_{true};
  canp::LogWriter link_log_;  ///< RunOptions::record_link_path: the internal link's verdicts
  bool link_log_open_{false};
  bool link_log_ok_{true};
};

}  // namespace sim::detail
