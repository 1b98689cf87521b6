#!/usr/bin/env bash
# hal::Expected is [[nodiscard]] on the type: with the project's warning flags
# (warnings are errors) a call whose result is dropped does not compile, with
# either compiler; the same call with its result used, or cast to void on
# purpose, does. Run from the repository root:
#   bash tests/cli/expected_nodiscard.sh [BUILD_DIR]   (the build is not used)
# Ends with "expected_nodiscard.sh: N passed, M failed"; exit 0 only if M = 0.
set -uo pipefail

if [ ! -f hal/expected.hpp ]; then
  echo "expected_nodiscard.sh: run from the repository root" >&2
  exit 2
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# shellcheck source=tests/cli/lib.bash
source "$(dirname "$0")/lib.bash"

flags=(-std=c++20 -I. -Wall -Wextra -Werror -fno-exceptions -fno-rtti -fsyntax-only)

write() {  # write NAME BODY: a translation unit with two functions that can fail
  # (external linkage: an unused one must not be what refuses the file)
  cat >"$tmp/$1.cpp" <<EOF
#include "hal/expected.hpp"
hal::Expected<int, char> parse(int x) {
  if (x < 0) {
    return hal::make_error('n');
  }
  return x;
}
hal::Expected<void, char> check(int x) {
  if (x < 0) {
    return hal::make_error('n');
  }
  return {};
}
int main(int argc, char**) {
$2
}
EOF
}

write drop_value '  parse(argc);
  return 0;'
write drop_void '  check(argc);
  return 0;'
write use '  const auto r = parse(argc);
  if (!check(argc)) {
    return 1;
  }
  return r ? r.value() : 1;'
write void_cast '  (void)parse(argc);
  (void)check(argc);
  return 0;'

for cxx in g++ clang++; do
  if ! command -v "$cxx" >/dev/null; then
    fail "$cxx not found"
    continue
  fi
  echo "$cxx: a dropped result does not compile, a used one does"
  for bad in drop_value drop_void; do
    if "$cxx" "${flags[@]}" "$tmp/$bad.cpp" 2>"$tmp/$bad.$cxx.err"; then
      fail "$cxx compiled $bad.cpp, which drops a hal::Expected"
    elif grep -q -i 'nodiscard\|unused-result\|unused result' "$tmp/$bad.$cxx.err"; then
      pass
    else
      fail "$cxx refused $bad.cpp, but not for the dropped result" "$tmp/$bad.$cxx.err"
    fi
  done
  for good in use void_cast; do
    if "$cxx" "${flags[@]}" "$tmp/$good.cpp" 2>"$tmp/$good.$cxx.err"; then
      pass
    else
      fail "$cxx refused $good.cpp" "$tmp/$good.$cxx.err"
    fi
  done
done

summary expected_nodiscard.sh
