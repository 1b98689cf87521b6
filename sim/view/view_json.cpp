/**
 * @file view_json.cpp
 * @brief JSON writer of the view's data model (view_json.hpp).
 */
#include "sim/view/view_json.hpp"

#include <cmath>
#include <cstdio>

namespace view {
namespace {

/// A number with @p decimals digits after the point, or null.
void number(std::string& out, double v, int decimals) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  char buf[64];
  const int n = std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  if (n > 0 && static_cast<std::size_t>(n) < sizeof buf) {
    out.append(buf, static_cast<std::size_t>(n));
  } else {
    out += "null";
  }
}

constexpr int kMetres = 6;   ///< micrometres
constexpr int kSeconds = 6;  ///< microseconds
constexpr int kSpeed = 6;    ///< µm/s
constexpr int kAngle = 6;    ///< µrad: the encoders' resolution

/// x,y,z of @p p in metres, without brackets: a point and a segment share it.
void coordinates(std::string& out, const sim::Vec3& p) {
  number(out, p.x, kMetres);
  out += ',';
  number(out, p.y, kMetres);
  out += ',';
  number(out, p.z, kMetres);
}

void point(std::string& out, const sim::Vec3& p) {
  out += '[';
  coordinates(out, p);
  out += ']';
}

/// One flat array [ax, ay, az, bx, by, bz], as docs/VIEW.md gives a capsule's axis.
void segment(std::string& out, const sim::Vec3& a, const sim::Vec3& b) {
  out += '[';
  coordinates(out, a);
  out += ',';
  coordinates(out, b);
  out += ']';
}

/// A JSON string of @p text (quotes, backslashes and control characters escaped).
void string(std::string& out, const std::string& text) {
  out += '"';
  for (const char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20U) {
      char buf[8];
      (void)std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
      out += buf;
    } else {
      out += c;
    }
  }
  out += '"';
}

}  // namespace

std::string scene_json(const Scene& scene) {
  std::string out = "{\"source\":";
  string(out, scene.source);
  out += ",\"name\":";
  string(out, scene.name);
  out += ",\"period_s\":";
  number(out, scene.period_s, kSeconds);
  out += ",\"capsule_radius_m\":[";
  for (std::size_t k = 0U; k < scene.capsule_radius_m.size(); ++k) {
    out += k == 0U ? "" : ",";
    number(out, scene.capsule_radius_m[k], kMetres);
  }
  out += "],\"monitored\":[";
  for (std::size_t i = 0U; i < scene.monitored.size(); ++i) {
    out += i == 0U ? "" : ",";
    out += std::to_string(scene.monitored[i]);
  }
  out += "],\"operator\":{\"radius_m\":";
  number(out, scene.operator_radius_m, kMetres);
  out += ",\"height_m\":";
  number(out, scene.operator_height_m, kMetres);
  out += "},\"limits\":{\"tcp_speed_m_s\":";
  number(out, scene.limits.tcp_speed_max_m_s, kSpeed);
  out += ",\"min_distance_m\":";
  number(out, scene.limits.min_distance_m, kMetres);
  out += ",\"approach_m_s\":";
  number(out, scene.limits.max_rel_velocity_m_s, kSpeed);
  out += "},\"notice\":";
  string(out, kNotice);
  out += '}';
  return out;
}

void append_sample_json(std::string& out, const Sample& s) {
  out += "{\"t_s\":";
  number(out, s.t_s, kSeconds);
  out += ",\"counter\":";
  out += std::to_string(s.counter);
  out += ",\"q_rad\":[";
  for (std::size_t k = 0U; k < s.q_rad.size(); ++k) {
    out += k == 0U ? "" : ",";
    number(out, s.q_rad[k], kAngle);
  }
  out += "],\"capsules\":[";
  for (std::size_t k = 1U; k < sim::kPoints; ++k) {
    out += k == 1U ? "" : ",";
    segment(out, s.points_m[k - 1U], s.points_m[k]);
  }
  out += "],\"operator\":";
  segment(out, s.operator_bottom_m, s.operator_top_m);
  out += ",\"closest\":";
  if (s.closest_capsule == 0U) {
    out += "null";
  } else {
    out += "{\"capsule\":";
    out += std::to_string(s.closest_capsule);
    out += ",\"robot_m\":";
    point(out, s.closest_robot_m);
    out += ",\"operator_m\":";
    point(out, s.closest_operator_m);
    out += '}';
  }
  out += ",\"tcp_speed_m_s\":";
  number(out, s.tcp_speed_m_s, kSpeed);
  out += ",\"min_distance_m\":";
  number(out, s.min_distance_m, kMetres);
  out += ",\"approach_m_s\":";
  number(out, s.approach_m_s, kSpeed);
  out += ",\"sto_a\":\"";
  out += sto_half_name(s.sto_a);
  out += "\",\"sto_b\":\"";
  out += sto_half_name(s.sto_b);
  out += "\",\"torque_permitted\":";
  out += s.torque_permitted ? "true" : "false";
  out += ",\"state\":\"";
  out += s.state;
  out += "\",\"cause\":";
  if (s.cause == nullptr) {
    out += "null";
  } else {
    out += '"';
    out += s.cause;
    out += '"';
  }
  out += '}';
}

std::string timeline_json(const std::vector<Sample>& samples) {
  std::string out = "{\"samples\":[";
  out.reserve(samples.size() * 900U + 16U);
  for (std::size_t i = 0U; i < samples.size(); ++i) {
    if (i != 0U) {
      out += ",\n";
    }
    append_sample_json(out, samples[i]);
  }
  out += "]}";
  return out;
}

std::string script_safe(const std::string& json) {
  std::string out;
  out.reserve(json.size());
  for (std::size_t i = 0U; i < json.size(); ++i) {
    out += json[i];
    if (json[i] == '<' && i + 1U < json.size() && json[i + 1U] == '/') {
      out += '\\';
    }
  }
  return out;
}

}  // namespace view
