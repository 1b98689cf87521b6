/**
 * @file recording.cpp
 * @brief Logs read whole, merged, turned into samples (recording.hpp).
 */
#include "sim/view/recording.hpp"

#include <algorithm>
#include <cstdint>

#include "firmware/tools/bus_log_file.hpp"

namespace view {
namespace {

struct Stamped {
  std::uint64_t t_us{0U};
  hal::CanFrame frame{};
};

/// Every record of @p path appended to @p out; false with @p error on the first bad line.
bool read_all(const std::string& path, std::vector<Stamped>& out, std::string& error) {
  canp::LogReader reader;
  if (!reader.open(path.c_str())) {
    error = reader.error().message.data();  // names the file and the system's reason
    return false;
  }
  canp::LogRecord rec;
  for (;;) {
    const canp::LogReader::Next n = reader.next(rec);
    if (n == canp::LogReader::Next::end) {
      break;
    }
    if (n == canp::LogReader::Next::error) {
      error = path + ": " + reader.error().message.data();
      return false;
    }
    out.push_back(Stamped{rec.seconds * 1000000U + rec.nanoseconds / 1000U, rec.frame});
  }
  if (!reader.close()) {
    error = path + ": " + reader.error().message.data();
    return false;
  }
  return true;
}

}  // namespace

bool load_recording(const plc::CellConfig& cell, const std::vector<std::string>& paths,
                    std::vector<Sample>& samples, bool& link_seen, std::string& error) {
  std::vector<Stamped> frames;
  if (!std::all_of(paths.begin(), paths.end(),
                   [&](const std::string& path) { return read_all(path, frames, error); })) {
    return false;
  }
  std::stable_sort(frames.begin(), frames.end(),
                   [](const Stamped& a, const Stamped& b) { return a.t_us < b.t_us; });
  Timeline timeline;
  if (!timeline.init(cell, error)) {
    return false;
  }
  samples.clear();
  Sample s;
  for (const Stamped& f : frames) {
    if (timeline.on_frame(f.frame, f.t_us, s)) {
      samples.push_back(s);
    }
  }
  link_seen = timeline.link_seen();
  return true;
}

}  // namespace view
