/**
 * @file expected.hpp
 * @brief The result of an operation that can fail with a reason: either a
 * value of type T or an error of type E, never both, never neither.
 *
 * Every layer may include it (hal is the bottom layer). No heap, no
 * exceptions, no RTTI: the value or the error lives inside the object. The
 * type is [[nodiscard]]: a caller that drops a result without looking at it
 * does not compile (warnings are errors), so no refusal goes unnoticed.
 *
 *   hal::Expected<Cell, Why> load(...) {
 *     if (bad) { return hal::make_error(Why{...}); }
 *     return cell;
 *   }
 *   const auto cell = load(...);
 *   if (!cell) { report(cell.error()); }
 *
 * Expected<void, E> is the form for an operation that yields nothing but
 * can fail. Reading value() of a failed result, or error() of a successful
 * one, is a programming error: it stops the process (std::abort), which the
 * peer channel and the drives see as a silent channel, i.e. safe torque off.
 */
#pragma once

#include <cstdlib>
#include <new>
#include <type_traits>
#include <utility>

namespace hal {

/// An error on its way into an Expected (return make_error(e) or Unexpected{e}).
template <typename E>
class Unexpected {
 public:
  constexpr explicit Unexpected(const E& error) : error_{error} {}
  constexpr explicit Unexpected(E&& error) : error_{std::move(error)} {}
  [[nodiscard]] constexpr const E& error() const { return error_; }
  [[nodiscard]] constexpr E& error() { return error_; }

 private:
  E error_;
};

template <typename E>
Unexpected(E) -> Unexpected<E>;

/// The error @p error as the failed result of any Expected<T, E>.
template <typename E>
[[nodiscard]] constexpr Unexpected<std::decay_t<E>> make_error(E&& error) {
  return Unexpected<std::decay_t<E>>{std::forward<E>(error)};
}

namespace detail {

/// A result read the wrong way: a bug, not a run-time condition.
[[noreturn]] inline void wrong_access() {
  std::abort();
}

}  // namespace detail

/// A value of type T, or the error E that prevented it.
template <typename T, typename E>
class [[nodiscard]] Expected {
  static_assert(!std::is_reference_v<T> && !std::is_reference_v<E>, "store values, not references");
  static_assert(!std::is_void_v<E>, "an error needs a type");

 public:
  using value_type = T;
  using error_type = E;

  // Implicit on purpose, as std::expected: `return value;` and
  // `return make_error(e);` are the two ways a function answers.
  // cppcheck-suppress noExplicitConstructor
  // NOLINTNEXTLINE(google-explicit-constructor)
  Expected(const T& value) : value_(value), has_value_{true} {}
  // cppcheck-suppress noExplicitConstructor
  // NOLINTNEXTLINE(google-explicit-constructor)
  Expected(T&& value) : value_(std::move(value)), has_value_{true} {}
  template <typename G>
  // cppcheck-suppress noExplicitConstructor
  // NOLINTNEXTLINE(google-explicit-constructor)
  Expected(const Unexpected<G>& e) : error_(e.error()), has_value_{false} {}
  template <typename G>
  // cppcheck-suppress noExplicitConstructor
  // NOLINTNEXTLINE(google-explicit-constructor)
  Expected(Unexpected<G>&& e) : error_(std::move(e.error())), has_value_{false} {}

  Expected(const Expected& other) : has_value_{other.has_value_} { construct_from(other); }
  Expected(Expected&& other) noexcept : has_value_{other.has_value_} {
    construct_from(std::move(other));
  }
  Expected& operator=(const Expected& other) {
    if (this != &other) {
      destroy();
      has_value_ = other.has_value_;
      construct_from(other);
    }
    return *this;
  }
  Expected& operator=(Expected&& other) noexcept {
    if (this != &other) {
      destroy();
      has_value_ = other.has_value_;
      construct_from(std::move(other));
    }
    return *this;
  }
  ~Expected() { destroy(); }

  /// True when the operation succeeded and value() may be read.
  [[nodiscard]] bool has_value() const { return has_value_; }
  [[nodiscard]] explicit operator bool() const { return has_value_; }

  /// The value; only when has_value().
  [[nodiscard]] const T& value() const& {
    if (!has_value_) {
      detail::wrong_access();
    }
    return value_;
  }
  [[nodiscard]] T& value() & {
    if (!has_value_) {
      detail::wrong_access();
    }
    return value_;
  }
  [[nodiscard]] T&& value() && {
    if (!has_value_) {
      detail::wrong_access();
    }
    return std::move(value_);
  }

  /// Why the operation failed; only when !has_value().
  [[nodiscard]] const E& error() const {
    if (has_value_) {
      detail::wrong_access();
    }
    return error_;
  }

 private:
  template <typename Other>
  void construct_from(Other&& other) {
    if (has_value_) {
      ::new (static_cast<void*>(&value_)) T(std::forward<Other>(other).value_);
    } else {
      ::new (static_cast<void*>(&error_)) E(std::forward<Other>(other).error_);
    }
  }
  void destroy() {
    if (has_value_) {
      value_.~T();
    } else {
      error_.~E();
    }
  }

  union {
    T value_;
    E error_;
  };
  bool has_value_;
};

namespace detail {

/// What an Expected<void, E> holds when it succeeded.
struct Nothing {};

}  // namespace detail

/// Success without a value, or the error E: an Expected of nothing.
template <typename E>
class [[nodiscard]] Expected<void, E> {
 public:
  using value_type = void;
  using error_type = E;

  /// Success.
  Expected() : result_{detail::Nothing{}} {}
  template <typename G>
  // cppcheck-suppress noExplicitConstructor
  // NOLINTNEXTLINE(google-explicit-constructor)
  Expected(const Unexpected<G>& e) : result_{e} {}
  template <typename G>
  // cppcheck-suppress noExplicitConstructor
  // NOLINTNEXTLINE(google-explicit-constructor)
  Expected(Unexpected<G>&& e) : result_{std::move(e)} {}

  /// True when the operation succeeded.
  [[nodiscard]] bool has_value() const { return result_.has_value(); }
  [[nodiscard]] explicit operator bool() const { return result_.has_value(); }

  /// Why the operation failed; only when !has_value().
  [[nodiscard]] const E& error() const { return result_.error(); }

 private:
  Expected<detail::Nothing, E> result_;
};

}  // namespace hal
