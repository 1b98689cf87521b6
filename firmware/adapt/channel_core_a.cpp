/**
 * @file channel_core_a.cpp
 * @brief Channel A behind the engine's interface (its own unit: channel A's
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

}  // namespace plc
