/**
 * @file plc_param.cpp
 * @brief `plc-param`: the binary parameter image of a cell for the flashed
 * PLC (docs/PARAM_IMAGE.md), written from the cell file or shown and checked.
 *
 *   plc-param --config FILE --output OUT   write the image of FILE into OUT
 *   plc-param --show IMAGE                 print IMAGE's fields and check it
 */
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "firmware/adapt/channel_adapters.hpp"
#include "firmware/app/cli.hpp"
#include "firmware/config/config_loader.hpp"
#include "firmware/config/param_image.hpp"

namespace {

constexpr const char* kUsage =
    "Usage: plc-param --config FILE --output OUT\n"
    "       plc-param --show IMAGE\n"
    "The binary parameter image the flashed PLC reads at boot instead of the\n"
    "cell file (docs/PARAM_IMAGE.md): the cell's safety parameters in a fixed\n"
    "little-endian layout, the configuration signatures channel A and channel B\n"
    "compute for it, and a CRC-32 over all of it.\n"
    "\n"
    "Options:\n"
    "  --config FILE    the cell file (TOML, docs/CONFIG.md) to write the image of\n"
    "  --output OUT     where to write the image (replaced if it exists)\n"
    "  --show IMAGE     print the header, signatures and CRC of IMAGE and check it\n"
    "                   as the firmware does at boot\n"
    "  -h, --help       print this text and exit\n"
    "\n"
    "Exit status: with --config, 0 when the image is written, 1 when the channels\n"
    "compute different signatures for the cell (nothing written), 2 for a refused\n"
    "cell or a file that could not be written; with --show, 0 when IMAGE is\n"
    "valid, 1 when it is refused (the reason, e.g. param_crc, on stderr), 2 when\n"
    "it cannot be read. 2 for a bad command line.\n";

enum : int {
  kOptConfig = plc::cli::kLongOnly,
  kOptOutput,
  kOptShow,
};

constexpr option kOptions[] = {
    {"config", required_argument, nullptr, kOptConfig},
    {"output", required_argument, nullptr, kOptOutput},
    {"show", required_argument, nullptr, kOptShow},
    {"help", no_argument, nullptr, 'h'},
    {nullptr, 0, nullptr, 0},
};

constexpr plc::cli::Program kProgram{"plc-param", kUsage, "-:h", kOptions};

struct Args {
  const char* config{nullptr};
  const char* output{nullptr};
  const char* show{nullptr};
};

/// @return plc::cli::kProceed with @p args set, or the exit status (usage printed).
int parse(int argc, char** argv, Args& args) {
  const int status = plc::cli::parse(kProgram, argc, argv, [&args](int c, const char* arg) {
    switch (c) {
      case kOptConfig:
        args.config = arg;
        return plc::cli::kProceed;
      case kOptOutput:
        args.output = arg;
        return plc::cli::kProceed;
      case kOptShow:
        args.show = arg;
        return plc::cli::kProceed;
      default:
        return plc::cli::unexpected(kProgram, arg);
    }
  });
  if (status != plc::cli::kProceed) {
    return status;
  }
  if (args.show != nullptr && (args.config != nullptr || args.output != nullptr)) {
    return plc::cli::bad_usage(kProgram, "--show IMAGE goes alone, without --config or --output");
  }
  if (args.show == nullptr && (args.config == nullptr || args.output == nullptr)) {
    return plc::cli::bad_usage(kProgram,
                               "--config FILE --output OUT, or --show IMAGE, is required");
  }
  return plc::cli::kProceed;
}

/// A channel's signature of @p cell; a refusal is said on stderr. @return whether it computed one
bool signature(const hal::Expected<plc::ChannelLimits, plc::ChannelRefusal>& limits,
               std::uint32_t& out) {
  if (!limits) {
    std::array<char, plc::kRefusalTextCapacity> why{};
    plc::describe(limits.error(), why);
    (void)std::fprintf(stderr, "plc-param: cell refused: %s\n", why.data());
    return false;
  }
  out = limits.value().signature;
  return true;
}

int write_image(const char* path, const plc::ParamBuffer& image, std::size_t length) {
  std::FILE* f = std::fopen(path, "wb");
  if (f == nullptr) {
    (void)std::fprintf(stderr, "plc-param: %s: %s\n", path, std::strerror(errno));
    return 2;
  }
  const bool written = std::fwrite(image.data(), 1U, length, f) == length;
  const int write_errno = errno;
  const bool closed = std::fclose(f) == 0;
  if (!written || !closed) {
    (void)std::fprintf(stderr, "plc-param: %s: %s\n", path,
                       std::strerror(written ? errno : write_errno));
    (void)std::remove(path);  // half an image must not be flashed
    return 2;
  }
  return 0;
}

int make_image(const Args& args) {
  const hal::Expected<plc::CellConfig, plc::LoadError> loaded =
      plc::cli::load_cell(kProgram, args.config);
  if (!loaded) {
    return 2;
  }
  const plc::CellConfig& cell = loaded.value();
  std::uint32_t sig_a = 0U;
  std::uint32_t sig_b = 0U;
  if (!signature(plc::channel_a_limits(cell), sig_a) ||
      !signature(plc::channel_b_limits(cell), sig_b)) {
    return 2;
  }
  if (sig_a != sig_b) {
    (void)std::fprintf(stderr,
                       "plc-param: channel A signs the cell 0x%08X, channel B 0x%08X: no image\n",
                       sig_a, sig_b);
    return 1;
  }
  static plc::ParamBuffer image{};
  const hal::Expected<std::size_t, plc::ParamError> length = plc::encode(cell, sig_a, sig_b, image);
  if (!length) {
    (void)std::fprintf(stderr, "plc-param: %s: cannot encode: %s\n", args.config,
                       plc::param_error_name(length.error()));
    return 2;
  }
  return write_image(args.output, image, length.value());
}

/// Read at most one byte more than the capacity (to see that a file is too long).
bool read_file(const char* path, std::array<std::uint8_t, plc::kParamImageCapacity + 1U>& buf,
               std::size_t& length) {
  std::FILE* f = std::fopen(path, "rb");
  if (f == nullptr) {
    (void)std::fprintf(stderr, "plc-param: %s: %s\n", path, std::strerror(errno));
    return false;
  }
  length = std::fread(buf.data(), 1U, buf.size(), f);
  const bool failed = std::ferror(f) != 0;
  const int read_errno = errno != 0 ? errno : EIO;
  (void)std::fclose(f);
  if (failed) {
    (void)std::fprintf(stderr, "plc-param: %s: %s\n", path, std::strerror(read_errno));
    return false;
  }
  return true;
}

std::uint32_t le32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8U) |
         (static_cast<std::uint32_t>(p[2]) << 16U) | (static_cast<std::uint32_t>(p[3]) << 24U);
}

void print_header(const plc::ParamHeader& h) {
  std::array<char, 5> text{};
  for (std::size_t i = 0U; i < 4U; ++i) {
    const auto c = static_cast<unsigned char>((h.magic >> (8U * i)) & 0xFFU);
    text[i] = std::isprint(c) != 0 ? static_cast<char>(c) : '.';
  }
  (void)std::printf("magic = 0x%08X  # \"%s\", expected 0x%08X\n", h.magic, text.data(),
                    plc::kParamImageMagic);
  (void)std::printf("format_version = %u  # this build reads %u\n", h.version,
                    plc::kParamImageVersion);
  (void)std::printf("header_size = %u\n", h.header_size);
  (void)std::printf("payload_length = %u\n", h.payload_length);
}

/// The trailer as stored where the header puts it, if the file holds it.
void print_trailer(const plc::ParamHeader& h, const std::uint8_t* data, std::size_t length) {
  const std::size_t crc_at = static_cast<std::size_t>(h.header_size) + h.payload_length + 8U;
  if (crc_at > plc::kParamImageCapacity || crc_at + 4U > length) {
    (void)std::printf("# no trailer: the lengths put it past the file or the block\n");
    return;
  }
  (void)std::printf("signature_a = 0x%08X\n", le32(data + crc_at - 8U));
  (void)std::printf("signature_b = 0x%08X\n", le32(data + crc_at - 4U));
  (void)std::printf("crc32 = 0x%08X  # computed 0x%08X\n", le32(data + crc_at),
                    plc::param_crc32(data, crc_at));
}

int show_image(const char* path) {
  static std::array<std::uint8_t, plc::kParamImageCapacity + 1U> buf{};
  std::size_t length = 0U;
  if (!read_file(path, buf, length)) {
    return 2;
  }
  (void)std::printf("# %s: %zu bytes\n", path, length);
  plc::ParamHeader h;
  if (plc::peek_header(buf.data(), length, h)) {
    print_header(h);
    print_trailer(h, buf.data(), length);
  }
  plc::ParamError why = plc::ParamError::kBadLength;
  bool valid = false;
  if (length <= plc::kParamImageCapacity) {
    const hal::Expected<plc::DecodedImage, plc::ParamError> decoded =
        plc::decode(buf.data(), length);
    valid = decoded.has_value();
    if (!valid) {
      why = decoded.error();
    }
  }
  (void)std::printf("verifies = %s\n", valid ? "true" : "false");
  if (!valid) {
    (void)std::printf("error = \"%s\"\n", plc::param_error_name(why));
  }
  if (std::fflush(stdout) != 0 || std::ferror(stdout) != 0) {
    (void)std::fprintf(stderr, "plc-param: could not write the report: %s\n", std::strerror(errno));
    return 2;
  }
  if (!valid) {
    (void)std::fprintf(stderr, "plc-param: %s: image refused: %s%s\n", path,
                       plc::param_error_name(why),
                       length > plc::kParamImageCapacity ? " (larger than the block)" : "");
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  const int parsed = parse(argc, argv, args);
  if (parsed != plc::cli::kProceed) {
    return parsed;
  }
  return args.show != nullptr ? show_image(args.show) : make_image(args);
}
