/**
 * @file channel.cpp
 * @brief Channel A's cycle: input stage, then the checks on its joint state.
 */
#include "channel_a/channel.hpp"

namespace cha {

bool ChannelA::init(const Params& params) {
  stage_.reset();
  return checker_.init(params);
}

CycleResult ChannelA::cycle(const CycleInput& input) {
  CycleResult r;
  const InputResult in = stage_.step(checker_.params(), input);
  r.inputs_ok = in.inputs_ok && checker_.ready();
  r.input_fault = in.fault;
  r.input_fault_joint = in.fault_joint;
  r.checks = checker_.evaluate(in.state);
  return r;
}

}  // namespace cha
