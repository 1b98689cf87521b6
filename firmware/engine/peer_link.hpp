/**
 * @file peer_link.hpp
 * @brief This channel's side of the internal link: its own verdict out, the
 * peer's verdicts in, kept by counter until the vote takes them.
 *
 * The peer's verdict for a cycle is accepted once; a second verdict with the
 * same counter is a doubt (a repetition or a masquerade), never a correction.
 * A verdict counts for one vote of its counter at most, and only for a vote
 * of a cycle near it in the counter sequence: the 8-bit counter comes round
 * every 256 cycles, and a verdict held from an earlier round (the peer's
 * verdicts stopped coming) must never stand for the present one. No
 * allocation, fixed storage.
 */
#pragma once

#include <array>
#include <cstdint>

#include "can_protocol/link.hpp"
#include "hal/can_port.hpp"

namespace plc {

enum class ChannelId : std::uint8_t { kA, kB };

class PeerLink {
 public:
  /// What became of one frame from the link.
  enum class Received : std::uint8_t {
    kStored,    ///< a new verdict of the peer, kept
    kRefused,   ///< not a valid verdict frame of the peer
    kRepeated,  ///< a second verdict for a counter already held
  };

  void init(ChannelId id, hal::CanPort& link) {
    id_ = id;
    link_ = &link;
    held_ = {};
    next_ = 0U;
    seen_ = true;
  }

  /// The filter that lets only the peer's verdicts through.
  [[nodiscard]] hal::CanFilter peer_filter() const {
    return {id_ == ChannelId::kA ? canp::kLinkVerdictB : canp::kLinkVerdictA, 0x7FFU};
  }

  /// Send this channel's verdict.
  [[nodiscard]] hal::CanStatus send(const canp::LinkVerdict& v) const {
    return link_->send(canp::encode_link_verdict(id_ == ChannelId::kA, v));
  }

  /// Take one frame from the link; @p v holds it when kStored, @p why the
  /// reason when kRefused.
  [[nodiscard]] Received on_frame(const hal::CanFrame& frame, canp::LinkVerdict& v,
                                  canp::LinkFault& why);

  /// What the link's port learnt of its bus (lost frames among it).
  [[nodiscard]] hal::BusHealth health() const { return link_->health(); }

  /// The link's port, for a last look at its queue before a vote without the peer.
  [[nodiscard]] hal::CanPort& port() const { return *link_; }

  /// The peer's verdict for @p counter not yet voted on, or nullptr.
  [[nodiscard]] const canp::LinkVerdict* find(std::uint8_t counter) const;

  /**
   * @brief The cycle @p counter has been voted (with the peer's verdict or
   * without): its verdict no longer counts, though it is still recognised as
   * held (a repetition of it is a doubt), and every verdict further than
   * kHeldWindow counters from it either way is forgotten (late, or of an
   * earlier round of the counter).
   */
  void voted(std::uint8_t counter);

  /// How far a held verdict may lie from the cycle voted, either way: the peer
  /// runs ahead by fewer than the verdicts the link holds.
  static constexpr int kHeldWindow = 4;

  /// A vote had the peer's verdict (@p present) or not.
  /// @return true when the peer has just gone missing (logged once per episode)
  [[nodiscard]] bool note_presence(bool present) {
    const bool went_missing = !present && seen_;
    seen_ = present;
    return went_missing;
  }

  /// How long to wait for the peer's verdict: 3/4 of the cycle, so that the
  /// STO half for k leaves before cycle k + 1 is due.
  [[nodiscard]] static constexpr std::uint32_t wait_us(std::uint32_t period_us) {
    return period_us / 4U * 3U;
  }

 private:
  struct Held {
    bool valid{false};
    bool voted{false};  ///< its cycle was voted: held only to recognise a repetition
    canp::LinkVerdict v{};
  };

  ChannelId id_{ChannelId::kA};
  hal::CanPort* link_{nullptr};
  std::array<Held, kHeldWindow> held_{};  ///< the last four verdicts: the peer may run ahead
  std::size_t next_{0U};
  bool seen_{true};  ///< the last vote had the peer's verdict
};

}  // namespace plc
