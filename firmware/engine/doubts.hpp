/**
 * @file doubts.hpp
 * @brief Doubts about the inputs: a rejected frame, a bus error or a lost
 * frame on the field bus spoils the next decision; one on the internal link
 * spoils the next vote (the peer counts as missing). Any doubt means safe
 * torque off, even when the genuine data also arrived.
 *
 * The first cause of a doubt is kept until the decision (or vote) takes it;
 * the decision logs it once per episode of consecutive doubtful cycles.
 * The rejections themselves are logged at most kMaxPerSecond per second of
 * time, so that a babbling sender cannot flood the log.
 */
#pragma once

#include <cstdint>

namespace plc {

/// One kind of doubt (field bus or link).
class Doubt {
 public:
  /// What a decision takes.
  struct Taken {
    const char* cause{nullptr};  ///< the first cause since the last take; nullptr: none
    bool new_episode{false};     ///< the previous take had none: log it
  };

  void note(const char* cause) { pending_ = pending_ != nullptr ? pending_ : cause; }
  [[nodiscard]] bool pending() const { return pending_ != nullptr; }
  [[nodiscard]] const char* cause() const { return pending_; }

  /// Take the doubt for a decision; it is cleared.
  [[nodiscard]] Taken take() {
    const Taken t{pending_, pending_ != nullptr && !in_episode_};
    in_episode_ = pending_ != nullptr;
    pending_ = nullptr;
    return t;
  }

 private:
  const char* pending_{nullptr};
  bool in_episode_{false};
};

/// Rejection and bus-error events: at most kMaxPerSecond per second of time.
class LogRateLimit {
 public:
  static constexpr std::uint32_t kMaxPerSecond = 100U;

  /// @return whether one more event may be logged at @p t_us
  [[nodiscard]] bool allow(std::uint64_t t_us) {
    const std::uint64_t second = t_us / 1000000U;
    if (second != second_) {
      second_ = second;
      count_ = 0U;
    }
    return ++count_ <= kMaxPerSecond;
  }

 private:
  std::uint64_t second_{0U};
  std::uint32_t count_{0U};
};

}  // namespace plc
