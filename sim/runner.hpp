/**
 * @file runner.hpp
 * @brief Runs a scenario: the plant (kinematics, drives, brakes, handle,
 * teaching) against the PLC over the field bus only, one cycle at a time.
 *
 * Every cycle k at t_k = t_0 + k T the simulator
 *   1. takes the STO frames received since t_{k-1} into the drives' STO logic
 *      (drive.hpp) at their receive times;
 *   2. moves the joints over (t_{k-1}, t_k]: as commanded while torque was
 *      permitted, coasting and braking (brake.hpp) from the instant torque
 *      went off;
 *   3. sends the handle pair, then the six encoder pairs, all with counter k
 *      (the handle first, so that cycle k is decided on the handle of cycle k);
 *   4. evaluates the checks on that sample with its own kinematics
 *      (plant_checks.hpp), writes its CSV row, and computes the command for the
 *      next period from the current phase (scenario.hpp).
 * The PLC is either both channels in-process in virtual time (run_fast:
 * plc::VirtualPlc, deterministic, as fast as the CPU allows) or the real
 * channel processes on SocketCAN (run_realtime: absolute-time periodic timer).
 *
 * What the PLC did is read from the STO pairs the drives accept: the first
 * trip (state run -> tripped or fault), its cycle (the STO pair's counter is
 * the cycle it was decided on), a torque off without a trip, a resumption.
 * The check a trip was for is the simulator's own finding: of the checks
 * (and the e-stop, and the input plausibility) that failed in its own
 * computation since torque was last released, the one that failed first, ties
 * in the voter's order (e-stop, inputs, tcp_speed, joint_velocity,
 * joint_acceleration, min_distance, approach_velocity).
 */
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "can_protocol/icd.hpp"
#include "firmware/config/cell_config.hpp"
#include "sim/program.hpp"
#include "sim/scenario.hpp"
#include "sim/vec3.hpp"

namespace sim {

/// How to run.
struct RunOptions {
  std::uint32_t latency_us{100U};  ///< run_fast: delivery time of every frame on the virtual buses
  std::string csv_path;            ///< per-cycle CSV ("" for none)
  std::string record_path;         ///< candump log of the field bus ("" for none)
  /// candump log of the internal link's verdict frames, under the cell's
  /// bus.link ("" for none; run_fast only)
  std::string record_link_path;
  std::string program_out;  ///< write the taught program here ("" for none)
  std::string field_if;     ///< run_realtime: interface ("" for the cell's bus.field)
  bool keep_rows{false};    ///< fill RunResult::rows
};

/// One cycle as the CSV has it.
struct CycleRow {
  double time_s{0.0};
  std::uint8_t counter{0U};
  Joints q_rad{};
  Joints qd_rad_s{};
  double tcp_speed_m_s{0.0};
  double min_distance_m{0.0};
  double max_approach_m_s{0.0};
  bool torque{false};
  std::uint8_t sto_state{canp::state_byte(canp::PlcState::kStartup)};
};

/// What happened, as the simulator saw it.
struct Observed {
  bool torque_released{false};  ///< some STO pair permitted torque
  bool tripped{false};          ///< the PLC went from run to tripped or fault
  double trip_time_s{0.0};      ///< sample time of the trip cycle
  std::uint32_t trip_cycle{0U};
  std::uint8_t trip_counter{0U};
  /// The PLC state byte of the tripping STO pair.
  std::uint8_t trip_state{canp::state_byte(canp::PlcState::kRun)};
  std::string trip_check;  ///< the simulator's finding ("unknown" when none failed)
  double trip_value{0.0};  ///< the check's value at the trip cycle (simulator's)
  double trip_bound{0.0};
  std::uint32_t check_first_cycle{0U};  ///< first cycle the simulator saw that check fail
  bool torque_off_without_trip{false};
  double off_time_s{0.0};
  std::uint32_t off_cycle{0U};
  std::string off_check;
  bool resumed{false};      ///< after the trip, torque permitted in run again
  bool second_trip{false};  ///< a further trip after resuming
  bool stopped{false};      ///< the robot came to standstill after the first trip / torque off
  double stop_s{0.0};       ///< from the trip (or torque-off) cycle to standstill
  double reaction_s{0.0};   ///< from that cycle to the torque off at the drives
  double peak_tcp_speed_m_s{0.0};
  double min_distance_m{0.0};
  double max_approach_m_s{0.0};
  std::uint32_t cycles{0U};
  std::uint8_t final_state{canp::state_byte(canp::PlcState::kStartup)};
  /// Times the drive itself took torque off (a rejected pair, an SCT
  /// timeout: the PLC's halves came late or apart), the first's cause and
  /// sample time.
  std::uint32_t drive_torque_losses{0U};
  std::string drive_first_loss_cause{};
  double drive_first_loss_s{0.0};
  // The simulator's own truth, whatever the PLC did, on the cycles before the
  // PLC first took torque away (trip or torque off), or on all of them when it
  // never did (tests/availability: a missed trip is a failure here without one).
  std::string first_failed_check;  ///< "" when every check passed on those cycles
  std::uint32_t first_failed_cycle{0U};
  double first_failed_time_s{0.0};
  double first_failed_value{0.0};  ///< that check's value and bound on that cycle
  double first_failed_bound{0.0};
  double peak_joint_vel_ratio{0.0};        ///< max |qd_k| / qdot_ub_k on those cycles
  std::uint32_t peak_joint_vel_joint{0U};  ///< its joint (1..6)
  double peak_joint_acc_ratio{0.0};        ///< max |qdd_k| / qddot_ub_k on those cycles
  std::uint32_t peak_joint_acc_joint{0U};
  double truth_peak_tcp_m_s{0.0};  ///< as peak_tcp_speed_m_s etc., on those cycles
  double truth_min_distance_m{0.0};
  double truth_max_approach_m_s{0.0};
};

/// The outcome of a run.
struct RunResult {
  bool ran{false};  ///< false: bad input or set-up failure (error says which)
  std::string error;
  Observed observed{};
  bool matches{false};         ///< observed what the scenario expects
  std::string mismatch;        ///< why not, when it does not
  std::string summary;         ///< the one-line summary
  std::vector<CycleRow> rows;  ///< with RunOptions::keep_rows
  Program taught;              ///< the cycles recorded in phases with record = true
};

/**
 * @brief Run @p scenario against both PLC channels in-process, in virtual time
 * (plc::VirtualPlc), deterministically.
 */
[[nodiscard]] RunResult run_fast(const plc::CellConfig& cell, const Scenario& scenario,
                                 const RunOptions& options);

/**
 * @brief Run @p scenario in real time on SocketCAN against the PLC processes
 * (scripts/plc-pair), with an absolute-time periodic timer.
 */
[[nodiscard]] RunResult run_realtime(const plc::CellConfig& cell, const Scenario& scenario,
                                     const RunOptions& options);

/**
 * @brief Does @p o match what @p s expects, for a cell with @p stop_time_s and
 * the PLC reaction bound @p reaction_bound_s (SCT + T)?
 * @param[out] why the first reason it does not
 */
[[nodiscard]] bool outcome_matches(const Scenario& s, const Observed& o, double stop_time_s,
                                   double reaction_bound_s, std::string& why);

/// The one-line summary of a run.
[[nodiscard]] std::string summary_line(const Scenario& s, const Observed& o, bool matches,
                                       const std::string& why);

/// The simulator's own truth of a run (Observed::first_failed_*, peak joint ratios), one line.
[[nodiscard]] std::string truth_line(const Scenario& s, const Observed& o);

}  // namespace sim
