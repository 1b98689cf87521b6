/**
 * @file replay_main.cpp
 * @brief A main() for a fuzz harness without libFuzzer: runs
 * LLVMFuzzerTestOneInput once on every file given (directories: every regular
 * file in them, in name order) and exits 0 when none failed.
 *
 * It lets the normal build (g++, or whatever CXX_A is, with the project's
 * warnings) replay the committed corpus as a regression test in `make test`:
 * a harness invariant aborts, so a failing input ends the process with a
 * non-zero status, after a line that names the input.
 * Prints "<harness>: N inputs replayed".
 */
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <system_error>
#include <vector>

#include "tests/fuzz/fuzz_support.hpp"

namespace {

namespace fs = std::filesystem;

/// The input being run, for the message when a harness aborts on it.
const char* g_current = "";

/// SIGABRT/SIGSEGV: name the input (write() only: async-signal-safe), then die
/// of the same signal so that the exit status says what happened.
void on_fatal_signal(int sig) {
  constexpr char kPrefix[] = "replay: the harness failed on input ";
  (void)!write(STDERR_FILENO, kPrefix, sizeof kPrefix - 1U);
  (void)!write(STDERR_FILENO, g_current, std::strlen(g_current));
  (void)!write(STDERR_FILENO, "\n", 1U);
  (void)std::signal(sig, SIG_DFL);
  (void)std::raise(sig);
}

bool read_file(const fs::path& path, std::vector<std::uint8_t>& bytes) {
  std::ifstream in{path, std::ios::binary};
  if (!in) {
    return false;
  }
  bytes.assign(std::istreambuf_iterator<char>{in}, std::istreambuf_iterator<char>{});
  return !in.bad();
}

/// The files to replay: @p arg itself, or the regular files directly inside it.
bool collect(const fs::path& arg, std::vector<fs::path>& files) {
  std::error_code ec;
  if (fs::is_regular_file(arg, ec)) {
    files.push_back(arg);
    return true;
  }
  if (!fs::is_directory(arg, ec)) {
    return false;
  }
  std::vector<fs::path> inside;
  for (const fs::directory_entry& e : fs::directory_iterator{arg, ec}) {
    if (e.is_regular_file(ec)) {
      inside.push_back(e.path());
    }
  }
  std::sort(inside.begin(), inside.end());
  files.insert(files.end(), inside.begin(), inside.end());
  return !ec;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string name = argc > 0 ? fs::path{argv[0]}.filename().string() : "replay";
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s FILE_OR_DIR...\n", name.c_str());
    return 2;
  }
  std::vector<fs::path> files;
  for (int i = 1; i < argc; ++i) {
    if (!collect(fs::path{argv[i]}, files)) {
      std::fprintf(stderr, "%s: %s: no such file or directory\n", name.c_str(), argv[i]);
      return 2;
    }
  }
  (void)std::signal(SIGABRT, on_fatal_signal);
  (void)std::signal(SIGSEGV, on_fatal_signal);
  std::vector<std::uint8_t> bytes;
  for (const fs::path& f : files) {
    if (!read_file(f, bytes)) {
      std::fprintf(stderr, "%s: %s: cannot read\n", name.c_str(), f.c_str());
      return 2;
    }
    g_current = f.c_str();
    // A zero-length input is passed as a valid pointer, as libFuzzer does.
    const std::uint8_t empty = 0U;
    (void)LLVMFuzzerTestOneInput(bytes.empty() ? &empty : bytes.data(), bytes.size());
  }
  std::printf("%s: %zu inputs replayed\n", name.c_str(), files.size());
  return files.empty() ? 1 : 0;
}
