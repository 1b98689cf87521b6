/**
 * @file scenario.cpp
 * @brief Strict TOML reader of scenario files (toml++, exceptions off).
 */
#include "sim/scenario.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <numbers>
#include <sstream>
#include <string_view>

// As in firmware/config/config_loader.cpp: errors come back by value.
#include <toml++/toml.h>

#include "firmware/config/toml_bound.hpp"
#if TOML_EXCEPTIONS
#error "the scenario reader is built with -fno-exceptions: toml++ then reports errors by value"
#endif

namespace sim {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr std::size_t kMaxWaypoints = 1000U;
constexpr std::size_t kMaxPhases = 1000U;

/// Holds the first problem; every read returns false once one is found.
class Reader {
 public:
  explicit Reader(std::string source) : source_{std::move(source)} {}

  bool fail(const std::string& key, const toml::node* where, const std::string& reason) {
    if (!failed_) {
      failed_ = true;
      error_ = source_;
      if (where != nullptr && where->source().begin.line > 0U) {
        error_ += ":" + std::to_string(where->source().begin.line);
      }
      error_ += ": " + key + ": " + reason;
    }
    return false;
  }
  [[nodiscard]] bool ok() const { return !failed_; }
  [[nodiscard]] const std::string& error() const { return error_; }

  /// Refuse any key of @p t not in @p allowed.
  bool keys(const toml::table& t, const std::string& prefix,
            std::initializer_list<std::string_view> allowed) {
    for (auto&& [key, node] : t) {
      bool known = false;
      for (const std::string_view a : allowed) {
        known = known || key.str() == a;
      }
      if (!known) {
        return fail(prefix + std::string{key.str()}, &node, "unknown key");
      }
    }
    return ok();
  }

  /// A number (integer or float), finite, in [lo, hi] ((lo, hi] when lo_open).
  bool real(const toml::node* n, const std::string& key, double lo, double hi, bool lo_open,
            double& out) {
    if (!ok()) {
      return false;
    }
    double v = 0.0;
    if (const auto* i = n->as_integer(); i != nullptr) {
      v = static_cast<double>(i->get());
    } else if (const auto* f = n->as_floating_point(); f != nullptr) {
      v = f->get();
    } else {
      return fail(key, n, "wrong type: expected a number");
    }
    if (!std::isfinite(v)) {
      return fail(key, n, "not a finite number");
    }
    if ((lo_open ? !(v > lo) : !(v >= lo)) || !(v <= hi)) {
      char range[96];
      (void)std::snprintf(range, sizeof range, "out of range %c%g, %g]", lo_open ? '(' : '[', lo,
                          hi);
      return fail(key, n, range);
    }
    out = v;
    return true;
  }

  /// An optional number under @p key of @p t (untouched when absent).
  bool real_key(const toml::table& t, const std::string& prefix, const char* key, double lo,
                double hi, bool lo_open, double& out, bool required = false) {
    const toml::node* n = t.get(key);
    if (n == nullptr) {
      return required ? fail(prefix + key, nullptr, "missing required key") : ok();
    }
    return real(n, prefix + key, lo, hi, lo_open, out);
  }

  bool string_key(const toml::table& t, const std::string& prefix, const char* key,
                  std::string& out, bool required = false) {
    const toml::node* n = t.get(key);
    if (n == nullptr) {
      return required ? fail(prefix + key, nullptr, "missing required key") : ok();
    }
    const auto* s = n->as_string();
    if (s == nullptr) {
      return fail(prefix + key, n, "wrong type: expected a string");
    }
    out = std::string{s->get()};
    return ok();
  }

  bool bool_key(const toml::table& t, const std::string& prefix, const char* key, bool& out) {
    const toml::node* n = t.get(key);
    if (n == nullptr) {
      return ok();
    }
    const auto* b = n->as_boolean();
    if (b == nullptr) {
      return fail(prefix + key, n, "wrong type: expected true or false");
    }
    out = b->get();
    return ok();
  }

  /// An optional array of exactly N numbers, each in range, times @p scale.
  template <std::size_t N>
  bool reals_key(const toml::table& t, const std::string& prefix, const char* key, double lo,
                 double hi, double scale, std::array<double, N>& out, bool required = false) {
    const toml::node* n = t.get(key);
    const std::string name = prefix + key;
    if (n == nullptr) {
      return required ? fail(name, nullptr, "missing required key") : ok();
    }
    const toml::array* a = n->as_array();
    if (a == nullptr) {
      return fail(name, n, "wrong type: expected an array");
    }
    if (a->size() != N) {
      return fail(name, n,
                  "wrong array length (got, expected) = (" + std::to_string(a->size()) + ", " +
                      std::to_string(N) + ")");
    }
    for (std::size_t k = 0U; k < N; ++k) {
      double v = 0.0;
      if (!real(a->get(k), name + "[" + std::to_string(k) + "]", lo, hi, false, v)) {
        return false;
      }
      out[k] = v * scale;
    }
    return true;
  }

 private:
  std::string source_;
  std::string error_;
  bool failed_{false};
};

const toml::table* optional_table(Reader& r, const toml::table& root, const char* key) {
  const toml::node* n = root.get(key);
  if (n == nullptr) {
    return nullptr;
  }
  const toml::table* t = n->as_table();
  if (t == nullptr) {
    (void)r.fail(key, n, "wrong type: expected a table");
  }
  return t;
}

bool parse_kind(const std::string& s, PhaseKind& out) {
  static constexpr std::array<PhaseKind, 6> kinds{PhaseKind::kHold,    PhaseKind::kReset,
                                                  PhaseKind::kStrokes, PhaseKind::kJointProfile,
                                                  PhaseKind::kMoveTo,  PhaseKind::kPlayback};
  for (const PhaseKind k : kinds) {
    if (s == phase_kind_name(k)) {
      out = k;
      return true;
    }
  }
  return false;
}

bool read_phase(Reader& r, const toml::table& t, std::size_t index, Phase& p) {
  const std::string pre = "phase[" + std::to_string(index) + "].";
  std::string kind;
  if (!r.string_key(t, pre, "kind", kind, true)) {
    return false;
  }
  if (!parse_kind(kind, p.kind)) {
    return r.fail(pre + "kind", t.get("kind"),
                  "unknown phase kind (hold, reset, strokes, joint_profile, move_to, playback)");
  }
  const std::initializer_list<std::string_view> common{"kind",     "label", "duration_s",
                                                       "enabling", "estop", "record"};
  std::vector<std::string_view> allowed{common};
  switch (p.kind) {
    case PhaseKind::kHold:
      break;
    case PhaseKind::kReset:
      allowed.push_back("pulse_s");
      break;
    case PhaseKind::kStrokes:
      for (const char* k :
           {"waypoints_m", "frame", "speed_m_s", "path_accel_m_s2", "dwell_s", "settle_s"}) {
        allowed.push_back(k);
      }
      break;
    case PhaseKind::kJointProfile:
      for (const char* k : {"speed_deg_s", "accel_deg_s2", "jerk_deg_s3"}) {
        allowed.push_back(k);
      }
      break;
    case PhaseKind::kMoveTo:
      allowed.push_back("target_deg");
      allowed.push_back("speed_fraction");
      break;
    case PhaseKind::kPlayback:
      allowed.push_back("program");
      break;
  }
  for (auto&& [key, node] : t) {
    bool known = false;
    for (const std::string_view a : allowed) {
      known = known || key.str() == a;
    }
    if (!known) {
      return r.fail(pre + std::string{key.str()}, &node,
                    std::string{"unknown key for a phase of kind "} + phase_kind_name(p.kind));
    }
  }
  const bool needs_duration = p.kind == PhaseKind::kHold || p.kind == PhaseKind::kReset ||
                              p.kind == PhaseKind::kJointProfile;
  std::string enabling = "middle";
  std::string estop = "healthy";
  if (!r.string_key(t, pre, "label", p.label) ||
      !r.real_key(t, pre, "duration_s", 0.0, 600.0, true, p.duration_s, needs_duration) ||
      !r.string_key(t, pre, "enabling", enabling) || !r.string_key(t, pre, "estop", estop) ||
      !r.bool_key(t, pre, "record", p.record)) {
    return false;
  }
  if (enabling == "middle") {
    p.enabling = canp::Enabling::kEnabled;
  } else if (enabling == "released") {
    p.enabling = canp::Enabling::kReleased;
  } else if (enabling == "panic") {
    p.enabling = canp::Enabling::kPanic;
  } else {
    return r.fail(pre + "enabling", t.get("enabling"),
                  "expected \"released\", \"middle\" or \"panic\"");
  }
  if (estop != "healthy" && estop != "pressed") {
    return r.fail(pre + "estop", t.get("estop"), "expected \"healthy\" or \"pressed\"");
  }
  p.estop_healthy = estop == "healthy";

  switch (p.kind) {
    case PhaseKind::kHold:
      return r.ok();
    case PhaseKind::kReset:
      return r.real_key(t, pre, "pulse_s", 0.0, 10.0, true, p.pulse_s);
    case PhaseKind::kStrokes: {
      std::string frame = "relative";
      if (!r.real_key(t, pre, "speed_m_s", 0.0, 5.0, true, p.speed_m_s, true) ||
          !r.real_key(t, pre, "path_accel_m_s2", 0.0, 50.0, true, p.path_accel_m_s2) ||
          !r.real_key(t, pre, "dwell_s", 0.0, 60.0, false, p.dwell_s) ||
          !r.real_key(t, pre, "settle_s", 0.0, 60.0, false, p.settle_s) ||
          !r.string_key(t, pre, "frame", frame)) {
        return false;
      }
      if (frame != "relative" && frame != "world") {
        return r.fail(pre + "frame", t.get("frame"), "expected \"relative\" or \"world\"");
      }
      p.relative = frame == "relative";
      const toml::node* n = t.get("waypoints_m");
      const toml::array* a = n != nullptr ? n->as_array() : nullptr;
      if (a == nullptr || a->empty() || a->size() > kMaxWaypoints) {
        return r.fail(pre + "waypoints_m", n,
                      n == nullptr ? "missing required key"
                                   : "expected an array of 1 to 1000 [x, y, z] points");
      }
      for (std::size_t i = 0U; i < a->size(); ++i) {
        const toml::array* pt = a->get(i)->as_array();
        const std::string name = pre + "waypoints_m[" + std::to_string(i) + "]";
        if (pt == nullptr || pt->size() != 3U) {
          return r.fail(name, a->get(i), "expected [x, y, z]");
        }
        std::array<double, 3> xyz{};
        for (std::size_t c = 0U; c < 3U; ++c) {
          if (!r.real(pt->get(c), name + "[" + std::to_string(c) + "]", -10.0, 10.0, false,
                      xyz[c])) {
            return false;
          }
        }
        p.waypoints_m.push_back(Vec3{xyz[0], xyz[1], xyz[2]});
      }
      return r.ok();
    }
    case PhaseKind::kJointProfile:
      return r.reals_key(t, pre, "speed_deg_s", -3600.0, 3600.0, kDegToRad, p.speed_rad_s, true) &&
             r.reals_key(t, pre, "accel_deg_s2", 0.0, 36000.0, kDegToRad, p.accel_rad_s2, true) &&
             r.reals_key(t, pre, "jerk_deg_s3", 0.0, 1e6, kDegToRad, p.jerk_rad_s3);
    case PhaseKind::kMoveTo:
      return r.reals_key(t, pre, "target_deg", -720.0, 720.0, kDegToRad, p.target_rad, true) &&
             r.real_key(t, pre, "speed_fraction", 0.0, 1.0, true, p.speed_fraction);
    case PhaseKind::kPlayback:
      return r.string_key(t, pre, "program", p.program, true);
  }
  return r.ok();
}

}  // namespace

const char* expect_name(Expect e) {
  switch (e) {
    case Expect::kNoTrip:
      return "no_trip";
    case Expect::kTrip:
      return "trip";
    case Expect::kTorqueOff:
      return "torque_off";
    case Expect::kTripThenRun:
      return "trip_then_run";
  }
  return "unknown";
}

const char* phase_kind_name(PhaseKind k) {
  switch (k) {
    case PhaseKind::kHold:
      return "hold";
    case PhaseKind::kReset:
      return "reset";
    case PhaseKind::kStrokes:
      return "strokes";
    case PhaseKind::kJointProfile:
      return "joint_profile";
    case PhaseKind::kMoveTo:
      return "move_to";
    case PhaseKind::kPlayback:
      return "playback";
  }
  return "unknown";
}

bool known_check_name(const std::string& name) {
  for (const char* n : {"tcp_speed", "joint_velocity", "joint_acceleration", "min_distance",
                        "approach_velocity", "estop", "enabling"}) {
    if (name == n) {
      return true;
    }
  }
  return false;
}

bool load_scenario_text(const std::string& text, const std::string& source_name, Scenario& out,
                        std::string& error) {
  const std::uint32_t deep_line = plc::line_of_dot_past_bound(text);
  if (deep_line != 0U) {
    error = source_name + ":" + std::to_string(deep_line) + ": more than " +
            std::to_string(plc::kMaxTomlDots) + " '.' in the file: a scenario holds far fewer";
    return false;
  }
  toml::parse_result parsed = toml::parse(std::string_view{text}, std::string_view{source_name});
  if (!parsed) {
    error = source_name + ":" + std::to_string(parsed.error().source().begin.line) +
            ": not valid TOML: " + std::string{parsed.error().description()};
    return false;
  }
  const toml::table& root = parsed.table();
  Reader r{source_name};
  Scenario s;
  s.source = source_name;
  std::string expect;
  if (!r.keys(root, "",
              {"name", "description", "expect", "check", "cell", "start_q_deg", "admittance",
               "operator", "brake", "phase"}) ||
      !r.string_key(root, "", "name", s.name, true) ||
      !r.string_key(root, "", "description", s.description) ||
      !r.string_key(root, "", "expect", expect, true) ||
      !r.string_key(root, "", "check", s.check) || !r.string_key(root, "", "cell", s.cell) ||
      !r.reals_key(root, "", "start_q_deg", -720.0, 720.0, kDegToRad, s.start_q_rad, true)) {
    error = r.error();
    return false;
  }
  bool expect_known = false;
  for (const Expect e :
       {Expect::kNoTrip, Expect::kTrip, Expect::kTorqueOff, Expect::kTripThenRun}) {
    if (expect == expect_name(e)) {
      s.expect = e;
      expect_known = true;
    }
  }
  if (!expect_known) {
    (void)r.fail("expect", root.get("expect"),
                 "expected \"no_trip\", \"trip\", \"torque_off\" or \"trip_then_run\"");
  } else if (s.expect == Expect::kNoTrip && !s.check.empty()) {
    (void)r.fail("check", root.get("check"), "a no_trip scenario names no check");
  } else if (s.expect != Expect::kNoTrip && !known_check_name(s.check)) {
    (void)r.fail("check", root.get("check"),
                 s.check.empty() ? "missing required key (this expect needs a check)"
                                 : "unknown check name");
  } else if (s.expect == Expect::kTorqueOff && s.check != "enabling") {
    (void)r.fail("check", root.get("check"),
                 "torque off without a trip comes from the enabling device: check = \"enabling\"");
  }
  if (const toml::table* a = optional_table(r, root, "admittance"); a != nullptr) {
    (void)(r.keys(*a, "admittance.",
                  {"mass_kg", "damping_n_s_m", "orientation_gain_1_s", "dls_lambda"}) &&
           r.real_key(*a, "admittance.", "mass_kg", 0.0, 1000.0, true, s.admittance.mass_kg) &&
           r.real_key(*a, "admittance.", "damping_n_s_m", 0.0, 10000.0, false,
                      s.admittance.damping_n_s_m) &&
           r.real_key(*a, "admittance.", "orientation_gain_1_s", 0.0, 1000.0, false,
                      s.admittance.orientation_gain_1_s) &&
           r.real_key(*a, "admittance.", "dls_lambda", 0.0, 10.0, true, s.admittance.dls_lambda));
  }
  if (const toml::table* o = optional_table(r, root, "operator"); o != nullptr) {
    (void)(r.keys(*o, "operator.", {"stiffness_n_m", "damping_n_s_m", "force_max_n"}) &&
           r.real_key(*o, "operator.", "stiffness_n_m", 0.0, 1e6, false, s.op.stiffness_n_m) &&
           r.real_key(*o, "operator.", "damping_n_s_m", 0.0, 1e5, false, s.op.damping_n_s_m) &&
           r.real_key(*o, "operator.", "force_max_n", 0.0, 1e4, true, s.op.force_max_n));
  }
  if (const toml::table* b = optional_table(r, root, "brake"); b != nullptr) {
    (void)(r.keys(*b, "brake.", {"engage_delay_s", "ramp_s", "cap_qddot_max"}) &&
           r.real_key(*b, "brake.", "engage_delay_s", 0.0, 10.0, false, s.brake_delay_s) &&
           r.real_key(*b, "brake.", "ramp_s", 0.0, 100.0, true, s.brake_ramp_s) &&
           r.real_key(*b, "brake.", "cap_qddot_max", 0.0, 100.0, false, s.brake_cap_qddot_max));
  }
  const toml::node* phases = root.get("phase");
  const toml::array* arr = phases != nullptr ? phases->as_array() : nullptr;
  if (r.ok() && (arr == nullptr || arr->empty() || arr->size() > kMaxPhases)) {
    (void)r.fail("phase", phases,
                 phases == nullptr ? "missing required table array [[phase]]"
                                   : "expected 1 to 1000 [[phase]] tables");
  }
  for (std::size_t i = 0U; r.ok() && i < arr->size(); ++i) {
    const toml::table* t = arr->get(i)->as_table();
    if (t == nullptr) {
      (void)r.fail("phase[" + std::to_string(i) + "]", arr->get(i), "expected a table");
      break;
    }
    Phase p;
    if (read_phase(r, *t, i, p)) {
      s.phases.push_back(std::move(p));
    }
  }
  if (!r.ok()) {
    error = r.error();
    return false;
  }
  out = std::move(s);
  return true;
}

bool load_scenario_file(const std::string& path, Scenario& out, std::string& error) {
  errno = 0;
  std::ifstream in{path};
  if (!in) {
    error = path + ": " + (errno != 0 ? std::strerror(errno) : "cannot be read");
    return false;
  }
  std::ostringstream text;
  text << in.rdbuf();
  return load_scenario_text(text.str(), path, out, error);
}

}  // namespace sim
