/**
 * @file producer.hpp
 * @brief A scripted robot for engine tests: the ICD pairs of six drives and
 * the handle, injected onto a field bus once per cycle.
 */
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "can_protocol/icd.hpp"
#include "hal/can_frame.hpp"

namespace testrig {

/// The handle as the operator holds it.
struct Handle {
  canp::Enabling enabling{canp::Enabling::kEnabled};
  bool estop_healthy{true};
  bool reset_pressed{false};
};

/// Joint 1 turning at a given speed, every other joint at rest at 0.
/// Where the handle's pair goes in a cycle's frames. The handle is a producer
/// of its own: the ICD fixes no order. A sample counts in the first cycle
/// whose encoder data completes after it.
enum class HandleOrder : std::uint8_t {
  kBeforeEncoders,  ///< counts in the cycle it is sent with
  kAfterEncoders,   ///< as its COB-ID's priority places it: counts a cycle later
};

class Producer {
 public:
  explicit Producer(std::uint32_t period_us, std::uint8_t first_counter = 100U,
                    HandleOrder order = HandleOrder::kBeforeEncoders)
      : period_us_{period_us}, counter_{first_counter}, order_{order} {}

  /// Queue one cycle's 14 frames at @p t_us (10 us apart) and advance joint 1,
  /// on a plc::VirtualPlc or straight on a hal::VirtualBus (anything with
  /// inject(frame, at_us)).
  template <typename FieldBus>
  void cycle(FieldBus& p, std::uint64_t t_us, const Handle& h, double joint1_rad_s) {
    q1_rad_ += joint1_rad_s * static_cast<double>(period_us_) * 1e-6;
    std::uint64_t at = t_us;
    if (order_ == HandleOrder::kBeforeEncoders) {
      send_handle(p, at, h);
      at += 20U;
    }
    for (std::size_t axis = 1U; axis <= 6U; ++axis) {
      canp::FramePair pair;
      const bool one = axis == 1U;
      (void)canp::encode_encoder(
          axis,
          canp::EncoderSample{
              one ? static_cast<std::int32_t>(std::lround(q1_rad_ * 1e6)) : 0,
              one ? static_cast<std::int16_t>(std::lround(joint1_rad_s * 1e3)) : std::int16_t{0},
              counter_},
          pair);
      if (!drop_axis_ || axis != drop_axis_) {
        (void)p.inject(pair.normal, at);
        (void)p.inject(pair.inverted, at + 10U);
      }
      at += 20U;
    }
    if (order_ == HandleOrder::kAfterEncoders) {
      send_handle(p, at, h);
    }
    last_counter_ = counter_;
    ++counter_;
  }

  [[nodiscard]] std::uint8_t last_counter() const { return last_counter_; }
  /// From now on, axis @p axis (1..6; 0 = none) sends nothing.
  void drop_axis(std::size_t axis) { drop_axis_ = axis; }
  /// From now on, the handle sends nothing.
  void drop_handle() { drop_handle_ = true; }

 private:
  template <typename FieldBus>
  void send_handle(FieldBus& p, std::uint64_t at_us, const Handle& h) const {
    if (drop_handle_) {
      return;
    }
    canp::FramePair pair;
    canp::encode_handle(canp::HandleSample{h.enabling, h.estop_healthy, h.reset_pressed, counter_},
                        pair);
    (void)p.inject(pair.normal, at_us);
    (void)p.inject(pair.inverted, at_us + 10U);
  }

  std::uint32_t period_us_;
  std::uint8_t counter_;
  std::uint8_t last_counter_{0U};
  double q1_rad_{0.0};
  std::size_t drop_axis_{0U};
  bool drop_handle_{false};
  HandleOrder order_;
};

}  // namespace testrig
