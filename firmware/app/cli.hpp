/**
 * @file cli.hpp
 * @brief The command-line conventions every program of the project follows,
 * those of can-utils' tools: options by getopt_long; `--help` or `-h` prints
 * the usage on stdout and exits 0; an unknown option, a missing argument or a
 * bad value prints one line naming it, then the usage on stderr, and exits 2;
 * a failed system call or file names the file and the errno text.
 *
 * Header-only, because each firmware/app source file is a program of its own.
 * Start-up only; no heap, no exceptions. Not thread-safe (getopt's globals).
 */
#pragma once

#include <getopt.h>

#include <cerrno>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "firmware/config/config_loader.hpp"

namespace plc::cli {

/// Exit status for a bad command line (and for --help when stdout fails).
inline constexpr int kExitUsage = 2;
/// parse()'s and the handlers' "go on": not an exit status.
inline constexpr int kProceed = -1;
/// What parse() hands the handler for an operand (a word that is no option).
inline constexpr int kOperand = 1;
/// getopt_long values of options without a short form start here (no char).
inline constexpr int kLongOnly = 256;
/// Longest one-line message option_message() writes.
inline constexpr std::size_t kMessageCapacity = 160U;

/**
 * A program's command line. `optstring` starts with "-:" (operands come in
 * order as kOperand, whatever POSIXLY_CORRECT says; a missing argument is
 * ':', not '?') and has 'h'; `options` has {"help", no_argument, nullptr,
 * 'h'} and ends with a zero entry; an option without a short form has a
 * value from kLongOnly on.
 */
struct Program {
  const char* name;
  const char* usage;
  const char* optstring;
  const option* options;
};

/// The cell file @p path; a refusal is said on stderr ("<program>:
/// configuration refused: <file>:<line>: <key>: <why>").
[[nodiscard]] inline hal::Expected<CellConfig, LoadError> load_cell(const Program& p,
                                                                    const char* path) {
  hal::Expected<CellConfig, LoadError> loaded = load_cell_file(path);
  if (!loaded) {
    (void)std::fprintf(stderr, "%s: configuration refused: %s\n", p.name,
                       loaded.error().message.data());
  }
  return loaded;
}

/// `--help`: the usage on stdout. @return 0, or kExitUsage if it could not be written.
[[nodiscard]] inline int help(const Program& p) {
  const bool written = std::fputs(p.usage, stdout) >= 0;
  return std::fflush(stdout) == 0 && written ? 0 : kExitUsage;
}

/// A bad command line: "NAME: MESSAGE", then the usage, on stderr. @return kExitUsage.
[[nodiscard]] inline int bad_usage(const Program& p, const char* message) {
  (void)std::fprintf(stderr, "%s: %s\n", p.name, message);
  (void)std::fputs(p.usage, stderr);
  return kExitUsage;
}

/// A bad value: "NAME: OPTION 'VALUE' EXPECTED", then the usage, on stderr. @return kExitUsage.
[[nodiscard]] inline int bad_value(const Program& p, const char* option_name, const char* value,
                                   const char* expected) {
  (void)std::fprintf(stderr, "%s: %s '%s' %s\n", p.name, option_name, value, expected);
  (void)std::fputs(p.usage, stderr);
  return kExitUsage;
}

/// An operand where the program takes none: "NAME: unexpected argument 'WORD'". @return kExitUsage.
[[nodiscard]] inline int unexpected(const Program& p, const char* word) {
  (void)std::fprintf(stderr, "%s: unexpected argument '%s'\n", p.name, word);
  (void)std::fputs(p.usage, stderr);
  return kExitUsage;
}

/// The long option whose getopt value is @p val; nullptr when none.
[[nodiscard]] inline const option* option_by_value(const option* options, int val) {
  for (const option* o = options; o->name != nullptr; ++o) {
    if (o->flag == nullptr && o->val == val) {
      return o;
    }
  }
  return nullptr;
}

/// How many long options begin with the @p length characters of @p name.
[[nodiscard]] inline int options_beginning_with(const option* options, const char* name,
                                                std::size_t length) {
  int n = 0;
  for (const option* o = options; o->name != nullptr; ++o) {
    if (std::strncmp(o->name, name, length) == 0) {
      ++n;
    }
  }
  return n;
}

/**
 * @brief The one-line reason of getopt_long's '?' or ':' (optstring "-:..."),
 * into @p out, without the program's name; to be called right after it.
 *
 * '?' with optopt 0: an unknown or ambiguous long option (argv[optind - 1]
 * is its word); '?' with the value of a known option given as "--name=...":
 * an argument to an option that takes none; any other '?': an unknown short
 * option, optopt. ':': a missing argument, named as the user wrote it.
 */
inline void option_message(const Program& p, int c, char* const argv[],
                           char (&out)[kMessageCapacity]) {
  const char* word = optind > 0 ? argv[optind - 1] : "";
  const bool long_form = std::strncmp(word, "--", 2U) == 0;
  const std::size_t name_length = std::strcspn(word, "=");
  const auto length = static_cast<int>(name_length);
  const option* known = optopt != 0 ? option_by_value(p.options, optopt) : nullptr;
  if (c == ':' && long_form) {
    (void)std::snprintf(out, sizeof out, "%.*s needs a value", length, word);
  } else if (c == ':') {
    (void)std::snprintf(out, sizeof out, "-%c needs a value", optopt);
  } else if (optopt == 0 && long_form &&
             options_beginning_with(p.options, word + 2, name_length - 2U) > 1) {
    (void)std::snprintf(out, sizeof out, "ambiguous option '%.*s'", length, word);
  } else if (optopt == 0) {
    (void)std::snprintf(out, sizeof out, "unknown option '%.*s'", length, word);
  } else if (known != nullptr && long_form) {
    (void)std::snprintf(out, sizeof out, "--%s takes no value", known->name);
  } else {
    (void)std::snprintf(out, sizeof out, "unknown option '-%c'", optopt);
  }
}

/// getopt_long's '?' or ':': the reason (option_message), then the usage. @return kExitUsage.
[[nodiscard]] inline int option_error(const Program& p, int c, char* const argv[]) {
  char message[kMessageCapacity] = {};
  option_message(p, c, argv, message);
  return bad_usage(p, message);
}

/**
 * @brief Run getopt_long over the command line.
 *
 * `-h`/`--help` prints the usage (exit 0), a getopt error the reason and
 * the usage (exit 2); every other option, with its argument (or nullptr),
 * and every operand, as kOperand, go in order to @p handle(c, arg), which
 * returns kProceed or the exit status that ends the parse.
 * @return kProceed when the program is to run, else its exit status
 */
template <typename Handler>
[[nodiscard]] int parse(const Program& p, int argc, char** argv, Handler handle) {
  optind = 0;  // glibc: start afresh (a parse may run more than once)
  opterr = 0;
  int status = kProceed;
  while (status == kProceed) {
    const int c = getopt_long(argc, argv, p.optstring, p.options, nullptr);
    if (c == -1) {
      break;
    }
    if (c == 'h') {
      return help(p);
    }
    status = c == '?' || c == ':' ? option_error(p, c, argv) : handle(c, optarg);
  }
  // What follows "--" is operands only.
  for (int i = optind; status == kProceed && i < argc; ++i) {
    status = handle(kOperand, argv[i]);
  }
  return status;
}

/// An unsigned decimal integer in [@p lo, @p hi]: digits only, no sign, no blank.
[[nodiscard]] inline bool parse_unsigned(const char* text, unsigned long lo, unsigned long hi,
                                         unsigned long& out) {
  if (text == nullptr || *text < '0' || *text > '9') {
    return false;
  }
  char* end = nullptr;
  errno = 0;
  const unsigned long v = std::strtoul(text, &end, 10);
  if (errno != 0 || end == nullptr || *end != '\0' || v < lo || v > hi) {
    return false;
  }
  out = v;
  return true;
}

}  // namespace plc::cli
