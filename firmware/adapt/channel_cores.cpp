/**
 * @file channel_cores.cpp
 * @brief Channel A and channel B behind the engine's interface.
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

const char* name_of(cha::InputFault f) {
  switch (f) {
    case cha::InputFault::kNone:
      return "none";
    case cha::InputFault::kWarmingUp:
      return "warming_up";
    case cha::InputFault::kMissing:
      return "missing";
    case cha::InputFault::kOutOfRange:
      return "out_of_range";
    case cha::InputFault::kStep:
      return "position_step";
    case cha::InputFault::kVelocityMismatch:
      return "velocity_mismatch";
  }
  return "unknown";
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

hal::Expected<void, ChannelRefusal> CoreA::init(const CellConfig& cell) {
  // The channel takes the parameters even when it refuses them: it then
  // judges every cycle unsafe.
  const bool taken = channel_.init(to_channel_a(cell));
  const hal::Expected<ChannelLimits, ChannelRefusal> derived = channel_a_limits(cell);
  if (!derived) {
    return hal::make_error(derived.error());
  }
  limits_ = derived.value();
  if (!taken) {
    return hal::make_error(checks_refused('A'));
  }
  return {};
}

CoreResult CoreA::cycle(const EncoderCycle& in) {
  cha::CycleInput input;
  for (std::size_t k = 0U; k < kJointCount; ++k) {
    input.axis[k] = cha::AxisSample{in.position_urad[k], in.velocity_mrad_s[k]};
  }
  input.counter = in.counter;
  input.complete = in.complete;
  const cha::CycleResult r = channel_.cycle(input);
  CoreResult out;
  out.verdict = from_channel_a(r.checks);
  out.inputs_ok = r.inputs_ok;
  out.input_fault = name_of(r.input_fault);
  out.input_fault_joint = r.input_fault_joint;
  return out;
}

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
