/**
 * @file scenario.hpp
 * @brief A simulator scenario: the phases the plant and the operator go
 * through, and the outcome the PLC is expected to produce. Read from TOML
 * (toml++, exceptions off), strictly: an unknown key, a wrong type or a value
 * out of range is refused with `<file>:<line>: <key>: <reason>`.
 *
 * Top level:
 *   name, description        strings (name required)
 *   expect                   "no_trip" | "trip" | "torque_off" | "trip_then_run"
 *   check                    with trip, torque_off, trip_then_run: "tcp_speed" |
 *                            "joint_velocity" | "joint_acceleration" | "min_distance" |
 *                            "approach_velocity" | "estop" | "enabling"
 *   cell                     optional: the cell file the scenario is written for
 *                            (relative to the working directory, the repository root)
 *   start_q_deg              6 numbers: the joints at power-up
 *   [admittance]             mass_kg, damping_n_s_m, orientation_gain_1_s, dls_lambda
 *   [operator]               stiffness_n_m, damping_n_s_m, force_max_n
 *   [brake]                  engage_delay_s, ramp_s, cap_qddot_max
 *                            (decel = min(qdot_max / ramp_s, cap_qddot_max * qddot_max))
 *   [[phase]]                one or more, in order; keys by kind:
 *     every kind: kind, label, duration_s, enabling ("released" | "middle" | "panic"),
 *                 estop ("healthy" | "pressed"), record (bool: add the cycles with
 *                 torque to the taught program)
 *     "hold"          the operator holds still (a moving arm is brought to rest
 *                     within the eq. (2) bounds); duration_s required
 *     "reset"         as hold, with the reset button pressed for pulse_s from the start
 *     "strokes"       admittance teaching along waypoints_m ([[x, y, z], ...];
 *                     frame = "relative" to the TCP at the phase start, or "world")
 *                     at speed_m_s, path_accel_m_s2, dwell_s at each waypoint,
 *                     settle_s after the last
 *     "joint_profile" programmed motion: each joint ramps its velocity to
 *                     speed_deg_s[k] at accel_deg_s2[k] (0: keeps its velocity),
 *                     jerk-limited by jerk_deg_s3[k] when given (0: a step);
 *                     duration_s required
 *     "move_to"       joint-space move to target_deg, minimum-jerk, at speed_fraction
 *                     (0..1] of the eq. (1) and (2) bounds
 *     "playback"      move to the start of program ("taught": the program recorded
 *                     so far in this run; else a CSV file, relative to the scenario
 *                     file), then play it back
 *   A motion phase (strokes, joint_profile, move_to, playback) ends when its
 *   motion is done, when duration_s (if given) has passed, or when torque goes
 *   off during it; hold and reset last duration_s whatever happens.
 */
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "can_protocol/icd.hpp"
#include "sim/admittance.hpp"
#include "sim/vec3.hpp"

namespace sim {

/// What the PLC is expected to do.
enum class Expect : std::uint8_t {
  kNoTrip,       ///< torque is released and the PLC never trips
  kTrip,         ///< the PLC trips, first for `check`; torque off within SCT + T, standstill within
                 ///< stop_time_s of it
  kTorqueOff,    ///< torque goes off without a trip (enabling device), robot stops in time
  kTripThenRun,  ///< as kTrip, then a reset releases torque again and no second trip follows
};

/// Stable name ("no_trip", "trip", "torque_off", "trip_then_run").
[[nodiscard]] const char* expect_name(Expect e);

enum class PhaseKind : std::uint8_t { kHold, kReset, kStrokes, kJointProfile, kMoveTo, kPlayback };

/// Stable name ("hold", "reset", "strokes", "joint_profile", "move_to", "playback").
[[nodiscard]] const char* phase_kind_name(PhaseKind k);

/// One phase of a scenario (see the file comment for the keys).
struct Phase {
  PhaseKind kind{PhaseKind::kHold};
  std::string label;
  double duration_s{0.0};  ///< hold, reset, joint_profile: its length; others: the most (0: none)
  canp::Enabling enabling{canp::Enabling::kEnabled};
  bool estop_healthy{true};
  bool record{false};
  double pulse_s{0.008};  ///< reset: how long the button is held
  // strokes
  std::vector<Vec3> waypoints_m;
  bool relative{true};
  double speed_m_s{0.5};
  double path_accel_m_s2{2.0};
  double dwell_s{0.0};
  double settle_s{0.5};
  // joint_profile
  Joints speed_rad_s{};
  Joints accel_rad_s2{};
  Joints jerk_rad_s3{};
  // move_to
  Joints target_rad{};
  double speed_fraction{0.3};
  // playback
  std::string program;
};

/// A whole scenario.
struct Scenario {
  std::string name;
  std::string description;
  std::string source;  ///< the file it was read from
  std::string cell;    ///< the cell file it is written for ("" when not named)
  Expect expect{Expect::kNoTrip};
  std::string check;  ///< the expected check, for every expect but no_trip
  Joints start_q_rad{};
  AdmittanceParams admittance{};
  OperatorParams op{};
  double brake_delay_s{0.005};
  double brake_ramp_s{0.30};
  double brake_cap_qddot_max{2.0};
  std::vector<Phase> phases;
};

/**
 * @brief Parse a scenario given as text.
 * @param source_name shown in messages; playback programs are found relative to its folder
 * @return false (with @p error) when refused
 */
[[nodiscard]] bool load_scenario_text(const std::string& text, const std::string& source_name,
                                      Scenario& out, std::string& error);

/// Read and parse a scenario file (see load_scenario_text).
[[nodiscard]] bool load_scenario_file(const std::string& path, Scenario& out, std::string& error);

/// True for the check names a scenario may expect.
[[nodiscard]] bool known_check_name(const std::string& name);

}  // namespace sim
