/**
 * @file sim_fixtures.hpp
 * @brief Shared pieces of the simulator's suites: the shipped cell's plant
 * kinematics, degrees, vector comparison, loading and running a scenario file.
 */
#pragma once

#include <string>

#include "firmware/config/config_loader.hpp"
#include "sim/plant_kinematics.hpp"
#include "sim/runner.hpp"
#include "sim/scenario.hpp"
#include "tests/support/cells.hpp"
#include "tests/support/cmocka.hpp"

namespace simtest {

using sim::Joints;
using sim::Vec3;
using testcells::deg;

/// The shipped cell's plant kinematics, built once per test binary.
inline const sim::PlantKinematics& shipped_kinematics() {
  static sim::PlantKinematics kin;
  static const bool ok = kin.init(testcells::shipped().robot);
  if (!ok) {
    std::abort();
  }
  return kin;
}

/// Joints in degrees to radians.
inline Joints joints_deg(double q1, double q2, double q3, double q4, double q5, double q6) {
  return Joints{deg(q1), deg(q2), deg(q3), deg(q4), deg(q5), deg(q6)};
}

/// Assert every coordinate of @p a is within @p tol of (@p ex, @p ey, @p ez).
#define assert_vec_near(a, ex, ey, ez, tol) \
  do {                                      \
    const sim::Vec3 avn_ = (a);             \
    assert_near(avn_.x, (ex), (tol));       \
    assert_near(avn_.y, (ey), (tol));       \
    assert_near(avn_.z, (ez), (tol));       \
  } while (0)

/// A scenario file of sim/scenarios/ (aborts the test when it does not load).
inline sim::Scenario scenario(const std::string& name) {
  sim::Scenario s;
  std::string error;
  if (!sim::load_scenario_file("sim/scenarios/" + name + ".toml", s, error)) {
    print_error("%s\n", error.c_str());
    fail();
  }
  return s;
}

/// The cell a scenario names (the shipped one when it names none).
inline plc::CellConfig cell_of(const sim::Scenario& s) {
  const std::string path = s.cell.empty() ? std::string{testcells::kShippedCell} : s.cell;
  const auto file = plc::load_cell_file(path.c_str());
  if (!file) {
    print_error("%s\n", file.error().message.data());
    fail();
  }
  return file.value();
}

/// Run a scenario in virtual time, with the per-cycle rows kept.
inline sim::RunResult run(const sim::Scenario& s) {
  sim::RunOptions opt;
  opt.keep_rows = true;
  const sim::RunResult r = sim::run_fast(cell_of(s), s, opt);
  if (!r.ran) {
    print_error("%s\n", r.error.c_str());
    fail();
  }
  std::printf("%s\n", r.summary.c_str());
  return r;
}

}  // namespace simtest
