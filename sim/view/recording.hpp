/**
 * @file recording.hpp
 * @brief A recording for plc-view: candump logs read whole (the project's
 * reader, firmware/tools/bus_log_file), merged in time order, and turned into
 * the timeline (timeline.hpp).
 */
#pragma once

#include <string>
#include <vector>

#include "firmware/config/cell_config.hpp"
#include "sim/view/timeline.hpp"

namespace view {

/**
 * @brief Read every log of @p paths (the field bus and the link may be in one
 * log or in two), merge their frames by receive time (a tie keeps the order
 * of @p paths, then of the lines) and compute the samples.
 * @return false when a file cannot be read or has a malformed line: @p error
 * names the file and the line ("x.log: bus log line 12: ...")
 */
[[nodiscard]] bool load_recording(const plc::CellConfig& cell,
                                  const std::vector<std::string>& paths,
                                  std::vector<Sample>& samples, bool& link_seen,
                                  std::string& error);

}  // namespace view
