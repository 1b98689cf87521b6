/**
 * @file options.hpp
 * @brief The command line of can-inject:
 *
 *     can-inject --robot IF --plc IF [--log FILE] [--seed N] [--random-rate P]
 *                [--random-kinds k1,k2,...] [--start-delay-s S] FAULT...
 *
 * Options take their value as the next word or after '=' (`--seed=7`), in any
 * order, before, between or after the FAULT words (fault_spec.hpp); getopt_long
 * reads them, so a unique prefix of an option's name works too.
 */
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "tests/inject/fault_spec.hpp"

namespace inject {

/// Exit status for bad arguments.
inline constexpr int kExitUsage = 2;

/// Everything the command line says.
struct Options {
  std::string robot_if;  ///< --robot
  std::string plc_if;    ///< --plc
  std::string log_path;  ///< --log; empty: standard output
  std::uint64_t seed{1U};
  bool seed_given{false};
  double random_rate{0.0};
  std::vector<RandomKind> random_kinds{default_random_kinds()};
  std::uint64_t start_delay_us{0U};
  std::vector<FaultSpec> faults;
  std::vector<std::string> args;  ///< the arguments as given (for the log's start record)
};

/// What parse_options() found.
enum class ParseOutcome : std::uint8_t {
  kRun,    ///< run with the options
  kHelp,   ///< --help (or -h): print help_text(), exit 0
  kError,  ///< bad arguments: print the message and usage_text() on stderr, exit kExitUsage
};

/**
 * @brief Parse the arguments (without the program name).
 * @param[out] error on kError: one line saying exactly what is wrong
 */
[[nodiscard]] ParseOutcome parse_options(const std::vector<std::string>& args, Options& out,
                                         std::string& error);

/// The usage: the synopsis, every option, the exit statuses (after an error, on stderr).
[[nodiscard]] const char* usage_text();

/// The --help text: usage_text(), then what the injector does, every fault word, the log.
[[nodiscard]] const char* help_text();

}  // namespace inject
