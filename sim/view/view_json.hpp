/**
 * @file view_json.hpp
 * @brief The JSON of docs/VIEW.md: the scene, one sample, the timeline.
 *
 * Numbers in fixed notation (metres and seconds to the micrometre and the
 * microsecond); a value that is not finite is written as null, which JSON
 * has in place of infinities and NaNs.
 */
#pragma once

#include <string>
#include <vector>

#include "sim/view/timeline.hpp"

namespace view {

/// `{"source": ..., "limits": {...}, "notice": ...}`.
[[nodiscard]] std::string scene_json(const Scene& scene);

/// One sample, appended to @p out.
void append_sample_json(std::string& out, const Sample& s);

/// `{"samples": [...]}`.
[[nodiscard]] std::string timeline_json(const std::vector<Sample>& samples);

/// @p json made safe inside an HTML `<script>` element: every `</` becomes `<\/`.
[[nodiscard]] std::string script_safe(const std::string& json);

/// The monitor's notice, as the page shows it.
inline constexpr const char* kNotice = "Monitor only: not a safety function.";

}  // namespace view
