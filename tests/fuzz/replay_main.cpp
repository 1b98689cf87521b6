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
#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include "firmware/app/cli.hpp"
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

/// The bytes of @p path; false with errno set when it cannot be read.
bool read_file(const fs::path& path, std::vector<std::uint8_t>& bytes) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    return false;
  }
  bytes.clear();
  std::uint8_t chunk[4096];
  std::size_t n = 0U;
  while ((n = std::fread(chunk, 1U, sizeof chunk, f)) > 0U) {
    bytes.insert(bytes.end(), chunk, chunk + n);
  }
  const int read_errno = std::ferror(f) != 0 ? (errno != 0 ? errno : EIO) : 0;
  (void)std::fclose(f);
  errno = read_errno;
  return read_errno == 0;
}

/// The files to replay: @p arg itself, or the regular files directly inside it;
/// false with the reason in @p ec.
bool collect(const fs::path& arg, std::vector<fs::path>& files, std::error_code& ec) {
  const fs::file_status st = fs::status(arg, ec);
  if (ec) {
    return false;
  }
  if (fs::is_regular_file(st)) {
    files.push_back(arg);
    return true;
  }
  if (!fs::is_directory(st)) {
    ec = std::make_error_code(std::errc::invalid_argument);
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
  const std::string usage =
      "Usage: " + name +
      " FILE_OR_DIR...\n"
      "Runs the fuzz harness once on every FILE given and on every regular file\n"
      "directly inside each DIR (in name order), without libFuzzer; a failed\n"
      "harness invariant aborts and names the input.\n"
      "Prints \"" +
      name +
      ": N inputs replayed\".\n"
      "\n"
      "Options:\n"
      "  -h, --help    print this text and exit\n"
      "\n"
      "Exit status: 0 when every input was replayed; 1 when there was none; 2 for\n"
      "a bad command line or an input that cannot be read; killed by SIGABRT or\n"
      "SIGSEGV when the harness failed on an input.\n";
  const option options[] = {{"help", no_argument, nullptr, 'h'}, {nullptr, 0, nullptr, 0}};
  const plc::cli::Program program{name.c_str(), usage.c_str(), "-:h", options};
  std::vector<fs::path> files;
  const int parsed = plc::cli::parse(program, argc, argv, [&](int /*c*/, const char* arg) {
    std::error_code ec;
    if (!collect(fs::path{arg}, files, ec)) {
      std::fprintf(stderr, "%s: %s: %s\n", name.c_str(), arg, ec.message().c_str());
      return 2;
    }
    return plc::cli::kProceed;
  });
  if (parsed != plc::cli::kProceed) {
    return parsed;
  }
  if (argc < 2) {
    return plc::cli::bad_usage(program, "no FILE_OR_DIR given");
  }
  (void)std::signal(SIGABRT, on_fatal_signal);
  (void)std::signal(SIGSEGV, on_fatal_signal);
  std::vector<std::uint8_t> bytes;
  for (const fs::path& f : files) {
    if (!read_file(f, bytes)) {
      std::fprintf(stderr, "%s: %s: %s\n", name.c_str(), f.c_str(), std::strerror(errno));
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
