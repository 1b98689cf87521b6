/**
 * @file channel_core_b.cpp
 * @brief Channel B behind the engine's interface (its own unit: channel B's
 * image links this one and not the other channel's).
 */
#include "firmware/adapt/channel_cores.hpp"

#include <limits>

namespace plc {
namespace {

/// The channel's own checks refused what its limits accepted: they share
/// the rule, so this names a defect of the channel rather than of the cell.
ChannelRefusal checks_refused(char channel) {
  return ChannelRefusal{channel, Refused::kChecks, 0U, std::numeric_limits<double>::quiet_NaN()};
}

const char* name_of(chb::IntakeIssue i) {
  switch (i) {
    case chb::IntakeIssue::kNone:
      return "none";
    case chb::IntakeIssue::kNoHistory:
      return "warming_up";
    case chb::IntakeIssue::kGap:
      return "missing";
    case chb::IntakeIssue::kOutOfRange:
      return "out_of_range";
    case chb::IntakeIssue::kJump:
      return "position_step";
    case chb::IntakeIssue::kRateMismatch:
      return "velocity_mismatch";
  }
  return "unknown";
}

}  // namespace

hal::Expected<void, ChannelRefusal> CoreB::init(const CellConfig& cell) {
  const bool taken = channel_.configure(to_channel_b(cell));
  const hal::Expected<ChannelLimits, ChannelRefusal> derived = channel_b_limits(cell);
  if (!derived) {
    return hal::make_error(derived.error());
  }
  limits_ = derived.value();
  if (!taken) {
    return hal::make_error(checks_refused('B'));
  }
  return {};
}

CoreResult CoreB::cycle(const EncoderCycle& in) {
  chb::Readings r;
  for (std::size_t k = 0U; k < kJointCount; ++k) {
    r.axis[k] = chb::AxisReading{in.position_urad[k], in.velocity_mrad_s[k]};
  }
  r.sequence = in.counter;
  r.all_present = in.complete;
  const chb::Outcome o = channel_.cycle(r);
  CoreResult out;
  out.verdict = from_channel_b(o.verdict);
  out.inputs_ok = o.inputs_trusted;
  out.input_fault = name_of(o.issue);
  out.input_fault_joint = o.issue_axis;
  return out;
}

}  // namespace plc
