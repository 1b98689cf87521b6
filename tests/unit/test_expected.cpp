/**
 * @file test_expected.cpp
 * @brief hal::Expected: a value or an error, never both; errors made with
 * make_error() or Unexpected; copies and assignments keep the kind and run
 * the destructors they must; the value of a failure (or the error of a
 * success) is never handed out; the result lives inside the object. That
 * dropping a result does not compile is checked by tests/cli/expected_nodiscard.sh.
 */
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdint>
#include <type_traits>

#include "hal/expected.hpp"
#include "tests/support/cmocka.hpp"

namespace {

enum class Why : std::uint8_t { kTooBig, kTooSmall };

hal::Expected<int, Why> halve(int x) {
  if (x % 2 != 0) {
    return hal::make_error(Why::kTooSmall);
  }
  return x / 2;
}

/// Counts the live instances, to see that the result destroys what it holds.
struct Tracked {
  static inline int live = 0;
  int v{0};
  explicit Tracked(int value) : v{value} { ++live; }
  Tracked(const Tracked& o) : v{o.v} { ++live; }
  Tracked(Tracked&& o) noexcept : v{o.v} { ++live; }
  Tracked& operator=(const Tracked&) = default;
  Tracked& operator=(Tracked&&) = default;
  ~Tracked() { --live; }
};

/// A value that can be moved but not copied.
struct MoveOnly {
  int v{0};
  explicit MoveOnly(int value) : v{value} {}
  MoveOnly(const MoveOnly&) = delete;
  MoveOnly& operator=(const MoveOnly&) = delete;
  MoveOnly(MoveOnly&&) noexcept = default;
  MoveOnly& operator=(MoveOnly&&) noexcept = default;
  ~MoveOnly() = default;
};

/// Runs @p body in a child process; true when the child was ended by SIGABRT.
template <typename Body>
bool aborts(Body body) {
  const pid_t pid = fork();
  if (pid == 0) {
    body();
    _exit(0);
  }
  int status = 0;
  if (pid < 0 || waitpid(pid, &status, 0) != pid) {
    return false;
  }
  return WIFSIGNALED(status) && WTERMSIG(status) == SIGABRT;
}

void a_result_made_from_a_value_holds_that_value(void** /*state*/) {
  const hal::Expected<int, Why> r = halve(8);
  assert_true(r.has_value());
  assert_true(static_cast<bool>(r));
  assert_int_equal(r.value(), 4);
}

void a_result_made_from_an_error_holds_that_error_and_no_value(void** /*state*/) {
  const hal::Expected<int, Why> r = halve(7);
  assert_false(r.has_value());
  assert_false(static_cast<bool>(r));
  assert_int_equal(static_cast<int>(r.error()), static_cast<int>(Why::kTooSmall));
}

void unexpected_and_make_error_make_the_same_failure(void** /*state*/) {
  const hal::Expected<int, Why> a = hal::Unexpected{Why::kTooBig};
  const hal::Expected<int, Why> b = hal::make_error(Why::kTooBig);
  assert_false(a.has_value());
  assert_false(b.has_value());
  assert_int_equal(static_cast<int>(a.error()), static_cast<int>(b.error()));
}

void a_result_tests_as_a_bool_only_explicitly(void** /*state*/) {
  static_assert(std::is_constructible_v<bool, hal::Expected<int, Why>>);
  static_assert(!std::is_convertible_v<hal::Expected<int, Why>, bool>);
  static_assert(!std::is_convertible_v<hal::Expected<void, Why>, bool>);
  if (const auto r = halve(2)) {
    assert_int_equal(r.value(), 1);
  } else {
    fail();
  }
}

void a_value_and_an_error_of_the_same_type_stay_apart(void** /*state*/) {
  const hal::Expected<int, int> ok = 5;
  const hal::Expected<int, int> failed = hal::make_error(5);
  assert_true(ok.has_value());
  assert_int_equal(ok.value(), 5);
  assert_false(failed.has_value());
  assert_int_equal(failed.error(), 5);
}

void a_void_result_made_by_default_is_a_success(void** /*state*/) {
  const hal::Expected<void, Why> r{};
  assert_true(r.has_value());
  assert_true(static_cast<bool>(r));
}

void a_void_result_made_from_an_error_holds_that_error(void** /*state*/) {
  const hal::Expected<void, Why> r = hal::make_error(Why::kTooBig);
  assert_false(r.has_value());
  assert_int_equal(static_cast<int>(r.error()), static_cast<int>(Why::kTooBig));
}

void a_copy_keeps_the_value_or_the_error(void** /*state*/) {
  const hal::Expected<int, Why> ok = halve(6);
  const hal::Expected<int, Why> failed = halve(5);
  const hal::Expected<int, Why> ok_copy = ok;
  const hal::Expected<int, Why> failed_copy = failed;
  assert_int_equal(ok_copy.value(), 3);
  assert_int_equal(static_cast<int>(failed_copy.error()), static_cast<int>(Why::kTooSmall));
  const hal::Expected<void, Why> void_failed = hal::make_error(Why::kTooBig);
  const hal::Expected<void, Why> void_copy = void_failed;
  assert_int_equal(static_cast<int>(void_copy.error()), static_cast<int>(Why::kTooBig));
}

void an_assignment_switches_the_kind_and_destroys_what_it_replaces(void** /*state*/) {
  Tracked::live = 0;
  {
    hal::Expected<Tracked, Tracked> r = Tracked{1};
    assert_int_equal(Tracked::live, 1);
    r = hal::Expected<Tracked, Tracked>{hal::make_error(Tracked{2})};
    assert_false(r.has_value());
    assert_int_equal(r.error().v, 2);
    assert_int_equal(Tracked::live, 1);
    const hal::Expected<Tracked, Tracked> other = Tracked{3};
    r = other;
    assert_true(r.has_value());
    assert_int_equal(r.value().v, 3);
    assert_int_equal(Tracked::live, 2);
    const hal::Expected<Tracked, Tracked>& same = r;
    r = same;  // self-assignment keeps the value
    assert_int_equal(r.value().v, 3);
    assert_int_equal(Tracked::live, 2);
  }
  assert_int_equal(Tracked::live, 0);
}

void a_move_only_value_can_be_moved_out(void** /*state*/) {
  hal::Expected<MoveOnly, Why> r = MoveOnly{9};
  hal::Expected<MoveOnly, Why> moved = std::move(r);
  const MoveOnly v = std::move(moved).value();
  assert_int_equal(v.v, 9);
}

void reading_the_value_of_a_failure_stops_the_process(void** /*state*/) {
  assert_true(aborts([] {
    const hal::Expected<int, Why> r = halve(3);
    (void)r.value();
  }));
  assert_false(aborts([] {
    const hal::Expected<int, Why> r = halve(4);
    (void)r.value();
  }));
}

void reading_the_error_of_a_success_stops_the_process(void** /*state*/) {
  assert_true(aborts([] {
    const hal::Expected<int, Why> r = halve(4);
    (void)r.error();
  }));
  assert_true(aborts([] {
    const hal::Expected<void, Why> r{};
    (void)r.error();
  }));
}

void the_value_or_the_error_lives_inside_the_result(void** /*state*/) {
  // One of them at a time, plus the flag: no pointer to storage elsewhere.
  static_assert(sizeof(hal::Expected<std::uint32_t, std::uint32_t>) <= 2U * sizeof(std::uint32_t));
  static_assert(sizeof(hal::Expected<void, std::uint8_t>) <= 2U);
  assert_true(sizeof(hal::Expected<std::uint64_t, std::uint8_t>) <= 16U);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(a_result_made_from_a_value_holds_that_value),
      cmocka_unit_test(a_result_made_from_an_error_holds_that_error_and_no_value),
      cmocka_unit_test(unexpected_and_make_error_make_the_same_failure),
      cmocka_unit_test(a_result_tests_as_a_bool_only_explicitly),
      cmocka_unit_test(a_value_and_an_error_of_the_same_type_stay_apart),
      cmocka_unit_test(a_void_result_made_by_default_is_a_success),
      cmocka_unit_test(a_void_result_made_from_an_error_holds_that_error),
      cmocka_unit_test(a_copy_keeps_the_value_or_the_error),
      cmocka_unit_test(an_assignment_switches_the_kind_and_destroys_what_it_replaces),
      cmocka_unit_test(a_move_only_value_can_be_moved_out),
      cmocka_unit_test(reading_the_value_of_a_failure_stops_the_process),
      cmocka_unit_test(reading_the_error_of_a_success_stops_the_process),
      cmocka_unit_test(the_value_or_the_error_lives_inside_the_result),
  };
  return cmocka_run_group_tests_name("expected", tests, nullptr, nullptr);
}
