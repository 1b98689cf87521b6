/**
 * @file program.cpp
 * @brief Program CSV files and playback.
 */
#include "sim/program.hpp"

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string_view>

namespace sim {
namespace {

constexpr std::size_t kLineCapacity = 1024U;
constexpr const char* kHeader =
    "cycle,q1_rad,q2_rad,q3_rad,q4_rad,q5_rad,q6_rad,qd1_rad_s,qd2_rad_s,qd3_rad_s,qd4_rad_s,"
    "qd5_rad_s,qd6_rad_s";

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f != nullptr) {
      (void)std::fclose(f);
    }
  }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

std::string line_error(const std::string& path, unsigned line, const char* what) {
  return path + ":" + std::to_string(line) + ": " + what;
}

/// Parse one number followed by ',' or the end of the line; advance @p p.
bool number(const char*& p, double& out) {
  char* end = nullptr;
  errno = 0;
  out = std::strtod(p, &end);
  if (end == p || errno != 0 || !std::isfinite(out)) {
    return false;
  }
  p = end;
  if (*p == ',') {
    ++p;
    return true;
  }
  return *p == '\0' || *p == '\n' || *p == '\r';
}

}  // namespace

bool write_program_csv(const std::string& path, const Program& program, std::string& error) {
  File f{std::fopen(path.c_str(), "w")};
  if (!f) {
    error = path + ": " + std::strerror(errno);
    return false;
  }
  bool ok = std::fprintf(f.get(), "# period_us = %u\n%s\n", program.period_us, kHeader) > 0;
  for (std::size_t i = 0U; ok && i < program.samples.size(); ++i) {
    const ProgramSample& s = program.samples[i];
    ok = std::fprintf(f.get(), "%zu", i) > 0;
    for (const double q : s.q_rad) {
      ok = ok && std::fprintf(f.get(), ",%.17g", q) > 0;
    }
    for (const double v : s.qd_rad_s) {
      ok = ok && std::fprintf(f.get(), ",%.17g", v) > 0;
    }
    ok = ok && std::fputc('\n', f.get()) != EOF;
  }
  std::FILE* raw = f.release();
  ok = std::fclose(raw) == 0 && ok;
  if (!ok) {
    error = path + ": write failed";
  }
  return ok;
}

bool read_program_csv(const std::string& path, Program& program, std::string& error) {
  File f{std::fopen(path.c_str(), "r")};
  if (!f) {
    error = path + ": " + std::strerror(errno);
    return false;
  }
  Program out;
  char line[kLineCapacity];
  unsigned number_of_line = 0U;
  bool header_seen = false;
  while (std::fgets(line, sizeof line, f.get()) != nullptr) {
    ++number_of_line;
    if (std::strchr(line, '\n') == nullptr && std::feof(f.get()) == 0) {
      error = line_error(path, number_of_line, "line too long");
      return false;
    }
    if (line[0] == '#') {
      constexpr std::string_view kPeriodKey = "# period_us = ";
      if (std::strncmp(line, kPeriodKey.data(), kPeriodKey.size()) == 0) {
        char* end = nullptr;
        const unsigned long period = std::strtoul(line + kPeriodKey.size(), &end, 10);
        if (end == line + kPeriodKey.size() || period > UINT32_MAX) {
          error = line_error(path, number_of_line, "bad period_us");
          return false;
        }
        out.period_us = static_cast<std::uint32_t>(period);
      }
      continue;
    }
    if (line[0] == '\n' || line[0] == '\0') {
      continue;
    }
    if (!header_seen) {
      if (std::strncmp(line, kHeader, std::strlen(kHeader)) != 0) {
        error = line_error(path, number_of_line, "expected the header line");
        return false;
      }
      header_seen = true;
      continue;
    }
    const char* p = line;
    double cycle = 0.0;
    ProgramSample s;
    bool ok = number(p, cycle) && cycle == static_cast<double>(out.samples.size());
    for (double& q : s.q_rad) {
      ok = ok && number(p, q);
    }
    for (double& v : s.qd_rad_s) {
      ok = ok && number(p, v);
    }
    if (!ok || (*p != '\0' && *p != '\n' && *p != '\r')) {
      error = line_error(path, number_of_line,
                         "expected cycle and 12 numbers, cycles counting 0, 1, ...");
      return false;
    }
    out.samples.push_back(s);
  }
  if (!header_seen) {
    error = path + ": no header line";
    return false;
  }
  program = std::move(out);
  return true;
}

bool ProgramPlayer::next(ProgramSample& out) {
  if (done()) {
    return false;
  }
  out = program_->samples[index_];
  ++index_;
  return true;
}

}  // namespace sim
