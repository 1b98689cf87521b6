/**
 * @file fp_stress.cpp
 * @brief fp-stress: does this (virtual) machine keep every process's and
 * thread's floating-point / SIMD register state exactly across context
 * switches? See README.md beside this file.
 *
 * Every worker (P processes x T threads, all running at the same time) does
 * the same work: kLanes independent logistic maps x = r*x*(1-x), r in
 * [3.9, 3.99), iterated K times, plus one x87 long double map, with MXCSR
 * set to round up. The maps are chaotic: a changed high or middle bit grows
 * until it changes the lane's final value, and so the digest (FNV-1a 64 over
 * the final bit patterns, the x87 value and MXCSR's control bits). A flip of
 * a lane's lowest bits dies out in about a quarter of the lanes (where the
 * orbit passes close to x = 1/2, the map squeezes it below one ulp), and the
 * few lanes whose r lies in a periodic window forget any change; a register
 * lost, zeroed or taken from another process changes many lanes at once.
 * The lanes are processed in blocks held in as many vector registers as the
 * ISA has, one accumulator per register, for all K iterations of a block; so
 * at any moment the registers hold live state.
 *
 * Each lane is the same sequence of IEEE double operations on every path
 * (t = 1 - x; t = t * x; x = t * r; no FMA: build with -ffp-contract=off),
 * so the digest is the same bit for bit whatever the ISA, compiler or
 * machine. --self-test checks that for every path this CPU has.
 *
 * x86-64 only (SSE2 is the baseline there).
 */
#include <getopt.h>
#include <immintrin.h>
#include <pthread.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cinttypes>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#if !defined(__x86_64__)
#error "fp_stress is for x86-64"
#endif

namespace {

// ------------------------------------------------------------------ the work

// Accumulators per block: all vector registers but one for the constant 1.0
// and one for the temporary (r is read from memory, as an operand).
constexpr int kAcc16 = 14;  // SSE2, AVX2 (and the scalar path): 16 registers
constexpr int kAcc32 = 30;  // AVX-512F: 32 registers
// Lanes per block: scalar 14, SSE2 28, AVX2 56, AVX-512F 240. kLanes is their
// least common multiple, so every path runs whole blocks only.
constexpr int kLanes = 1680;
static_assert(kLanes % (kAcc16 * 1) == 0 && kLanes % (kAcc16 * 2) == 0);
static_assert(kLanes % (kAcc16 * 4) == 0 && kLanes % (kAcc32 * 8) == 0);

// About 0.5 s for one worker on AVX2 (AMD EPYC, 2 cores, see README.md).
constexpr std::uint64_t kDefaultIterations = 3200000;
constexpr std::uint64_t kMaxIterations = 1ULL << 40;  // K * blocks must not overflow
constexpr std::uint64_t kDefaultSeed = 1;

// MXCSR during the work: all exceptions masked, round up (RC = 10), no
// FTZ/DAZ. Not the default (0x1F80), so a context switch that loses MXCSR
// changes the results. The flags (bits 0-5) are left out of the digest.
constexpr unsigned kWorkMxcsr = 0x5F80U;
constexpr unsigned kMxcsrFlags = 0x3FU;

enum class Isa { kScalar, kSse2, kAvx2, kAvx512 };
constexpr Isa kAllIsas[] = {Isa::kScalar, Isa::kSse2, Isa::kAvx2, Isa::kAvx512};

const char* isa_name(Isa isa) {
  switch (isa) {
    case Isa::kScalar:
      return "scalar";
    case Isa::kSse2:
      return "sse2";
    case Isa::kAvx2:
      return "avx2";
    case Isa::kAvx512:
      return "avx512";
  }
  return "?";
}

bool isa_supported(Isa isa) {
  switch (isa) {
    case Isa::kScalar:
    case Isa::kSse2:
      return true;  // x86-64 baseline
    case Isa::kAvx2:
      return __builtin_cpu_supports("avx2") != 0;  // also checks the OS enabled YMM state
    case Isa::kAvx512:
      return __builtin_cpu_supports("avx512f") != 0;
  }
  return false;
}

struct Lanes {
  alignas(64) double x[kLanes];
  alignas(64) double r[kLanes];
};

// One step of the x87 map, in the x87 registers (long double is the 80-bit
// format on x86-64; the kernel's default control word rounds to 64 bits).
inline long double x87_step(long double y, long double ry) {
  long double t = 1.0L - y;
  t = t * y;
  return t * ry;
}

// The kernels: one block of lanes for `iterations` steps. The x87 map's
// value stays in an x87 register all along and steps on the first
// `x87_steps` iterations (compute() spreads its K steps over the blocks, so
// it makes the same number on every path). Each kernel is two loops (with
// and without the x87 step) over one step_* function. noinline: nothing may
// move across the MXCSR change in compute().

// The scalar path is plain C++, kept scalar (mulsd, not mulpd): GCC with
// its vectorizers off for it, keeping the accumulators in registers; clang,
// whose SLP vectorizer no attribute turns off, with the loop over the lanes
// left rolled (accumulators in memory).
#if defined(__clang__)
#define FP_STRESS_SCALAR_ATTRIBUTES
#else
#define FP_STRESS_SCALAR_ATTRIBUTES __attribute__((optimize("no-tree-vectorize")))
#endif

FP_STRESS_SCALAR_ATTRIBUTES __attribute__((always_inline)) inline void step_scalar(
    double (&a)[kAcc16], const double* r) {
#if defined(__clang__)
#pragma clang loop vectorize(disable) interleave(disable) unroll(disable)
#else
#pragma GCC unroll 32
#endif
  for (int j = 0; j < kAcc16; ++j) {
    double t = 1.0 - a[j];
    t = t * a[j];
    a[j] = t * r[j];
  }
}

FP_STRESS_SCALAR_ATTRIBUTES __attribute__((noinline)) void block_scalar(const double* r, double* x,
                                                                        std::uint64_t iterations,
                                                                        std::uint64_t x87_steps,
                                                                        long double* y,
                                                                        long double ry) {
  double a[kAcc16];
  for (int j = 0; j < kAcc16; ++j) {
    a[j] = x[j];
  }
  long double yy = *y;
  std::uint64_t k = 0;
  for (; k < x87_steps; ++k) {
    step_scalar(a, r);
    yy = x87_step(yy, ry);
  }
  for (; k < iterations; ++k) {
    step_scalar(a, r);
  }
  for (int j = 0; j < kAcc16; ++j) {
    x[j] = a[j];
  }
  *y = yy;
}

__attribute__((always_inline, target("sse2"))) inline void step_sse2(__m128d (&a)[kAcc16],
                                                                     const double* r, __m128d one) {
#pragma GCC unroll 32
  for (int j = 0; j < kAcc16; ++j) {
    __m128d t = _mm_sub_pd(one, a[j]);
    t = _mm_mul_pd(t, a[j]);
    a[j] = _mm_mul_pd(t, _mm_load_pd(r + 2 * j));
  }
}

__attribute__((noinline, target("sse2"))) void block_sse2(const double* r, double* x,
                                                          std::uint64_t iterations,
                                                          std::uint64_t x87_steps, long double* y,
                                                          long double ry) {
  __m128d a[kAcc16];
  for (int j = 0; j < kAcc16; ++j) {
    a[j] = _mm_load_pd(x + 2 * j);
  }
  const __m128d one = _mm_set1_pd(1.0);
  long double yy = *y;
  std::uint64_t k = 0;
  for (; k < x87_steps; ++k) {
    step_sse2(a, r, one);
    yy = x87_step(yy, ry);
  }
  for (; k < iterations; ++k) {
    step_sse2(a, r, one);
  }
  for (int j = 0; j < kAcc16; ++j) {
    _mm_store_pd(x + 2 * j, a[j]);
  }
  *y = yy;
}

__attribute__((always_inline, target("avx2"))) inline void step_avx2(__m256d (&a)[kAcc16],
                                                                     const double* r, __m256d one) {
#pragma GCC unroll 32
  for (int j = 0; j < kAcc16; ++j) {
    __m256d t = _mm256_sub_pd(one, a[j]);
    t = _mm256_mul_pd(t, a[j]);
    a[j] = _mm256_mul_pd(t, _mm256_load_pd(r + 4 * j));
  }
}

__attribute__((noinline, target("avx2"))) void block_avx2(const double* r, double* x,
                                                          std::uint64_t iterations,
                                                          std::uint64_t x87_steps, long double* y,
                                                          long double ry) {
  __m256d a[kAcc16];
  for (int j = 0; j < kAcc16; ++j) {
    a[j] = _mm256_load_pd(x + 4 * j);
  }
  const __m256d one = _mm256_set1_pd(1.0);
  long double yy = *y;
  std::uint64_t k = 0;
  for (; k < x87_steps; ++k) {
    step_avx2(a, r, one);
    yy = x87_step(yy, ry);
  }
  for (; k < iterations; ++k) {
    step_avx2(a, r, one);
  }
  for (int j = 0; j < kAcc16; ++j) {
    _mm256_store_pd(x + 4 * j, a[j]);
  }
  *y = yy;
}

__attribute__((always_inline, target("avx512f"))) inline void step_avx512(__m512d (&a)[kAcc32],
                                                                          const double* r,
                                                                          __m512d one) {
#pragma GCC unroll 32
  for (int j = 0; j < kAcc32; ++j) {
    __m512d t = _mm512_sub_pd(one, a[j]);
    t = _mm512_mul_pd(t, a[j]);
    a[j] = _mm512_mul_pd(t, _mm512_load_pd(r + 8 * j));
  }
}

__attribute__((noinline, target("avx512f"))) void block_avx512(const double* r, double* x,
                                                               std::uint64_t iterations,
                                                               std::uint64_t x87_steps,
                                                               long double* y, long double ry) {
  __m512d a[kAcc32];
  for (int j = 0; j < kAcc32; ++j) {
    a[j] = _mm512_load_pd(x + 8 * j);
  }
  const __m512d one = _mm512_set1_pd(1.0);
  long double yy = *y;
  std::uint64_t k = 0;
  for (; k < x87_steps; ++k) {
    step_avx512(a, r, one);
    yy = x87_step(yy, ry);
  }
  for (; k < iterations; ++k) {
    step_avx512(a, r, one);
  }
  for (int j = 0; j < kAcc32; ++j) {
    _mm512_store_pd(x + 8 * j, a[j]);
  }
  *y = yy;
}

using BlockFn = void (*)(const double*, double*, std::uint64_t, std::uint64_t, long double*,
                         long double);

struct Kernel {
  BlockFn block;
  int block_lanes;
};

Kernel kernel_for(Isa isa) {
  switch (isa) {
    case Isa::kScalar:
      return {block_scalar, kAcc16};
    case Isa::kSse2:
      return {block_sse2, kAcc16 * 2};
    case Isa::kAvx2:
      return {block_avx2, kAcc16 * 4};
    case Isa::kAvx512:
      return {block_avx512, kAcc32 * 8};
  }
  return {block_scalar, kAcc16};
}

std::uint64_t splitmix64(std::uint64_t z) {
  z += 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// Start values: x0 an odd multiple of 2^-52 in (0, 1), r = 3.9 + 0.09 * u
// with u in [0, 1). Integer arithmetic, then exact conversions and one
// rounded multiply and add: the same on every machine. Some r fall in
// periodic windows (their lane settles on a cycle and forgets a flipped
// bit); most are chaotic.
__attribute__((noinline)) void init_work(std::uint64_t seed, Lanes* lanes, long double* y,
                                         long double* ry) {
  const std::uint64_t base = splitmix64(seed);
  for (int i = 0; i < kLanes; ++i) {
    const std::uint64_t h1 = splitmix64(base + 2U * static_cast<std::uint64_t>(i));
    const std::uint64_t h2 = splitmix64(base + 2U * static_cast<std::uint64_t>(i) + 1U);
    lanes->x[i] = static_cast<double>((h1 >> 12) | 1U) * 0x1p-52;
    lanes->r[i] = 3.9 + 0.09 * (static_cast<double>(h2 >> 11) * 0x1p-53);
  }
  const std::uint64_t h3 = splitmix64(base ^ 0x5851F42D4C957F2DULL);
  const std::uint64_t h4 = splitmix64(h3);
  *y = static_cast<long double>((h3 >> 1) | 1U) * 0x1p-63L;
  *ry = 3.9L + 0.09L * (static_cast<long double>(h4 >> 1) * 0x1p-63L);
}

class Fnv1a {
 public:
  void add(std::uint64_t v, int bytes) {
    for (int b = 0; b < bytes; ++b) {
      h_ ^= (v >> (8 * b)) & 0xFFU;
      h_ *= 0x100000001B3ULL;
    }
  }
  std::uint64_t value() const { return h_; }

 private:
  std::uint64_t h_ = 0xCBF29CE484222325ULL;
};

// The whole unit of work on one ISA path; returns its digest.
std::uint64_t compute(Isa isa, std::uint64_t iterations, std::uint64_t seed) {
  Lanes lanes;
  long double y = 0.0L;
  long double ry = 0.0L;
  init_work(seed, &lanes, &y, &ry);
  const Kernel kernel = kernel_for(isa);
  const unsigned saved_mxcsr = _mm_getcsr();
  _mm_setcsr(kWorkMxcsr);
  const auto blocks = static_cast<std::uint64_t>(kLanes / kernel.block_lanes);
  for (std::uint64_t b = 0; b < blocks; ++b) {
    const std::uint64_t x87_steps = iterations * (b + 1) / blocks - iterations * b / blocks;
    const std::size_t first =
        static_cast<std::size_t>(b) * static_cast<std::size_t>(kernel.block_lanes);
    kernel.block(lanes.r + first, lanes.x + first, iterations, x87_steps, &y, ry);
  }
  const unsigned work_mxcsr = _mm_getcsr();
  _mm_setcsr(saved_mxcsr);

  Fnv1a h;
  for (int i = 0; i < kLanes; ++i) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &lanes.x[i], sizeof bits);
    h.add(bits, 8);
  }
  // The 80-bit x87 value: 64-bit significand, then sign and exponent (the
  // bytes past them are padding).
  unsigned char y_bytes[sizeof(long double)] = {};
  std::memcpy(y_bytes, &y, sizeof y);
  std::uint64_t significand = 0;
  std::uint64_t sign_exponent = 0;
  std::memcpy(&significand, y_bytes, 8);
  sign_exponent =
      static_cast<std::uint64_t>(y_bytes[8]) | (static_cast<std::uint64_t>(y_bytes[9]) << 8);
  h.add(significand, 8);
  h.add(sign_exponent, 2);
  h.add(work_mxcsr & ~kMxcsrFlags, 4);
  return h.value();
}

// ------------------------------------------------------------------ options

struct Config {
  Isa isa = Isa::kScalar;
  std::uint64_t iterations = kDefaultIterations;
  std::uint64_t seed = kDefaultSeed;
  int threads = 1;
  int processes = 1;
  bool have_expect = false;
  std::uint64_t expect = 0;
  bool self_test = false;
};

constexpr int kExitOk = 0;
constexpr int kExitMismatch = 1;
constexpr int kExitUsage = 2;
constexpr int kExitError = 3;
constexpr int kMaxWorkers = 4096;

void usage(std::FILE* out, const char* prog) {
  std::fprintf(out,
               "Usage: %s [OPTION]...\n"
               "Checks that the machine keeps every process's and thread's FP/SIMD\n"
               "register state across context switches: P processes x T threads, all\n"
               "running at once, each iterating %d chaotic logistic maps (in as many\n"
               "vector registers as the ISA has, MXCSR rounding up) and one\n"
               "x87 map, and print a digest of the results; every digest must be the\n"
               "same, on every ISA path and machine.\n"
               "\n"
               "Options:\n"
               "  --isa auto|scalar|sse2|avx2|avx512\n"
               "                     the path (default auto: the widest this CPU has)\n"
               "  --iterations K     iterations per lane, 1 to 2^40 (default %" PRIu64
               ")\n"
               "  --seed S           seed of the start values (default %" PRIu64
               ")\n"
               "  --threads T        threads per process, each doing the work (default 1)\n"
               "  --processes P      processes: P-1 forked children and this one (default 1)\n"
               "  --expect HEX       the digest every worker must give (16 hex digits);\n"
               "                     without it the workers must agree with each other\n"
               "  --self-test        run every path this CPU has on the same work, one\n"
               "                     after the other in one thread, and compare their\n"
               "                     digests (and with --expect); --isa, --threads and\n"
               "                     --processes do not apply\n"
               "  -h, --help         this text\n"
               "\n"
               "Output: 'worker P.T isa=ISA digest=HEX' per worker, then\n"
               "'fp_stress: N workers, isa=ISA, M mismatches' (M: workers that differ from\n"
               "--expect, or else from the digest most workers gave).\n"
               "\n"
               "Exit status: 0 no mismatch, 1 mismatch, 2 usage error, 3 error (the ISA\n"
               "asked for is not available, or fork, pipe, pthread_create or waitpid\n"
               "failed, or a child process did not finish normally).\n",
               prog, kLanes, kDefaultIterations, kDefaultSeed);
}

bool parse_u64(const char* s, std::uint64_t* out) {
  if (s == nullptr || *s == '\0' || *s == '-' || *s == '+') {
    return false;
  }
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(s, &end, 0);
  if (errno != 0 || end == s || *end != '\0') {
    return false;
  }
  *out = v;
  return true;
}

bool parse_count(const char* s, int* out) {
  std::uint64_t v = 0;
  if (!parse_u64(s, &v) || v < 1 || v > static_cast<std::uint64_t>(kMaxWorkers)) {
    return false;
  }
  *out = static_cast<int>(v);
  return true;
}

bool parse_digest(const char* s, std::uint64_t* out) {
  if (std::strlen(s) != 16) {
    return false;
  }
  std::uint64_t v = 0;
  for (int i = 0; i < 16; ++i) {
    const char c = s[i];
    unsigned d = 0;
    if (c >= '0' && c <= '9') {
      d = static_cast<unsigned>(c - '0');
    } else if (c >= 'a' && c <= 'f') {
      d = static_cast<unsigned>(c - 'a' + 10);
    } else if (c >= 'A' && c <= 'F') {
      d = static_cast<unsigned>(c - 'A' + 10);
    } else {
      return false;
    }
    v = (v << 4) | d;
  }
  *out = v;
  return true;
}

bool parse_isa(const char* s, bool* is_auto, Isa* isa) {
  *is_auto = std::strcmp(s, "auto") == 0;
  if (*is_auto) {
    return true;
  }
  for (const Isa i : kAllIsas) {
    if (std::strcmp(s, isa_name(i)) == 0) {
      *isa = i;
      return true;
    }
  }
  return false;
}

// 0: parsed; -1: --help (done, exit 0); else the exit status.
int parse_options(int argc, char** argv, Config* cfg) {
  enum : int { kOptIsa = 256, kOptIterations, kOptSeed, kOptThreads, kOptProcesses, kOptExpect };
  const option long_options[] = {
      {"isa", required_argument, nullptr, kOptIsa},
      {"iterations", required_argument, nullptr, kOptIterations},
      {"seed", required_argument, nullptr, kOptSeed},
      {"threads", required_argument, nullptr, kOptThreads},
      {"processes", required_argument, nullptr, kOptProcesses},
      {"expect", required_argument, nullptr, kOptExpect},
      {"self-test", no_argument, nullptr, 's'},
      {"help", no_argument, nullptr, 'h'},
      {nullptr, 0, nullptr, 0},
  };
  bool isa_auto = true;
  for (;;) {
    const int c = getopt_long(argc, argv, "h", long_options, nullptr);
    if (c == -1) {
      break;
    }
    bool ok = true;
    const char* what = "";
    switch (c) {
      case 'h':
        usage(stdout, argv[0]);
        return -1;
      case 's':
        cfg->self_test = true;
        break;
      case kOptIsa:
        ok = parse_isa(optarg, &isa_auto, &cfg->isa);
        what = "--isa";
        break;
      case kOptIterations:
        ok = parse_u64(optarg, &cfg->iterations) && cfg->iterations > 0 &&
             cfg->iterations <= kMaxIterations;
        what = "--iterations";
        break;
      case kOptSeed:
        ok = parse_u64(optarg, &cfg->seed);
        what = "--seed";
        break;
      case kOptThreads:
        ok = parse_count(optarg, &cfg->threads);
        what = "--threads";
        break;
      case kOptProcesses:
        ok = parse_count(optarg, &cfg->processes);
        what = "--processes";
        break;
      case kOptExpect:
        ok = parse_digest(optarg, &cfg->expect);
        cfg->have_expect = ok;
        what = "--expect";
        break;
      default:  // getopt_long has said what is wrong
        usage(stderr, argv[0]);
        return kExitUsage;
    }
    if (!ok) {
      std::fprintf(stderr, "fp_stress: bad value for %s: '%s'\n", what, optarg);
      usage(stderr, argv[0]);
      return kExitUsage;
    }
  }
  if (optind < argc) {
    std::fprintf(stderr, "fp_stress: unexpected argument '%s'\n", argv[optind]);
    usage(stderr, argv[0]);
    return kExitUsage;
  }
  if (cfg->processes * cfg->threads > kMaxWorkers) {
    std::fprintf(stderr, "fp_stress: at most %d workers (processes x threads)\n", kMaxWorkers);
    usage(stderr, argv[0]);
    return kExitUsage;
  }
  if (isa_auto) {
    for (const Isa i : kAllIsas) {
      if (isa_supported(i)) {
        cfg->isa = i;  // kAllIsas is narrowest first
      }
    }
  } else if (!isa_supported(cfg->isa)) {
    std::fprintf(stderr, "fp_stress: this CPU (or its OS) does not support --isa %s\n",
                 isa_name(cfg->isa));
    return kExitError;
  }
  return 0;
}

// ------------------------------------------------------------------ workers

struct Worker {
  const Config* cfg = nullptr;
  std::uint64_t digest = 0;
};

// One worker's outcome; valid is false where it did not run or report.
struct Result {
  std::uint64_t digest = 0;
  bool valid = false;
};

void* worker_main(void* arg) {
  Worker* w = static_cast<Worker*>(arg);
  w->digest = compute(w->cfg->isa, w->cfg->iterations, w->cfg->seed);
  return nullptr;
}

// Runs cfg.threads workers in this process at once; false (reported) if a
// thread could not be created or joined.
bool run_threads(const Config& cfg, std::vector<Result>* results) {
  std::vector<Worker> workers(static_cast<std::size_t>(cfg.threads));
  std::vector<pthread_t> ids(workers.size());
  results->assign(workers.size(), Result{});
  std::size_t started = 0;
  bool ok = true;
  for (; started < workers.size(); ++started) {
    workers[started].cfg = &cfg;
    const int rc = pthread_create(&ids[started], nullptr, worker_main, &workers[started]);
    if (rc != 0) {
      std::fprintf(stderr, "fp_stress: pthread_create: %s\n", std::strerror(rc));
      ok = false;
      break;
    }
  }
  for (std::size_t i = 0; i < started; ++i) {
    const int rc = pthread_join(ids[i], nullptr);
    if (rc != 0) {
      std::fprintf(stderr, "fp_stress: pthread_join: %s\n", std::strerror(rc));
      ok = false;
      continue;
    }
    (*results)[i] = {workers[i].digest, true};
  }
  return ok;
}

bool write_all(int fd, const void* data, std::size_t size) {
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::write(fd, p, size);
    if (n < 0) {
      if (errno == EINTR) {
        continue;
      }
      return false;
    }
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

// Reads up to size bytes (less at end of file); -1 on error.
ssize_t read_all(int fd, void* data, std::size_t size) {
  char* p = static_cast<char*>(data);
  std::size_t got = 0;
  while (got < size) {
    const ssize_t n = ::read(fd, p + got, size - got);
    if (n < 0) {
      if (errno == EINTR) {
        continue;
      }
      return -1;
    }
    if (n == 0) {
      break;
    }
    got += static_cast<std::size_t>(n);
  }
  return static_cast<ssize_t>(got);
}

struct Child {
  pid_t pid = -1;
  int fd = -1;  // read end of the pipe the child sends its digests through
};

// Forks the children (each runs its threads, sends the digests, exits),
// runs this process's threads, then collects the children. results gets
// processes x threads entries, process-major. false (reported) on an error.
bool run_all(const Config& cfg, std::vector<Result>* results) {
  const std::size_t per_process = static_cast<std::size_t>(cfg.threads);
  std::vector<Child> children;
  bool ok = true;
  std::fflush(stdout);
  std::fflush(stderr);
  for (int p = 1; p < cfg.processes; ++p) {
    int fds[2];
    if (::pipe(fds) != 0) {
      std::perror("fp_stress: pipe");
      ok = false;
      break;
    }
    const pid_t pid = ::fork();
    if (pid < 0) {
      std::perror("fp_stress: fork");
      ::close(fds[0]);
      ::close(fds[1]);
      ok = false;
      break;
    }
    if (pid == 0) {
      ::close(fds[0]);
      for (const Child& c : children) {
        ::close(c.fd);
      }
      std::vector<Result> mine;
      const bool threads_ok = run_threads(cfg, &mine);
      std::vector<std::uint64_t> digests;
      for (const Result& r : mine) {
        digests.push_back(r.digest);
      }
      const bool sent =
          threads_ok && write_all(fds[1], digests.data(), digests.size() * sizeof digests[0]);
      if (threads_ok && !sent) {
        std::perror("fp_stress: write to parent");
      }
      std::fflush(stderr);
      ::_exit(sent ? 0 : kExitError);
    }
    ::close(fds[1]);
    children.push_back({pid, fds[0]});
  }

  if (!run_threads(cfg, results)) {
    ok = false;
  }
  results->resize(per_process * static_cast<std::size_t>(cfg.processes));

  for (std::size_t i = 0; i < children.size(); ++i) {
    const Child& c = children[i];
    std::vector<std::uint64_t> theirs(per_process);
    const std::size_t want = per_process * sizeof theirs[0];
    const ssize_t got = read_all(c.fd, theirs.data(), want);
    if (got < 0) {
      std::perror("fp_stress: read from child");
    }
    ::close(c.fd);
    int status = 0;
    pid_t w = -1;
    do {
      w = ::waitpid(c.pid, &status, 0);
    } while (w < 0 && errno == EINTR);
    bool child_ok = false;
    if (w < 0) {
      std::perror("fp_stress: waitpid");
    } else if (WIFSIGNALED(status)) {
      std::fprintf(stderr, "fp_stress: process %zu (pid %d) killed by signal %d (%s)\n", i + 1,
                   static_cast<int>(c.pid), WTERMSIG(status), strsignal(WTERMSIG(status)));
    } else if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      std::fprintf(stderr, "fp_stress: process %zu (pid %d) exited with status %d\n", i + 1,
                   static_cast<int>(c.pid), WEXITSTATUS(status));
    } else if (got != static_cast<ssize_t>(want)) {
      std::fprintf(stderr, "fp_stress: process %zu sent %zd of %zu bytes\n", i + 1, got, want);
    } else {
      child_ok = true;
      for (std::size_t t = 0; t < per_process; ++t) {
        (*results)[(i + 1) * per_process + t] = {theirs[t], true};
      }
    }
    ok = ok && child_ok;
  }
  return ok;
}

// The workers that differ from --expect, or else from the digest most of
// them gave.
int count_mismatches(const Config& cfg, const std::vector<Result>& results) {
  std::uint64_t reference = cfg.expect;
  if (!cfg.have_expect) {
    std::size_t best = 0;
    for (const Result& a : results) {
      std::size_t n = 0;
      for (const Result& b : results) {
        n += a.digest == b.digest ? 1U : 0U;
      }
      if (n > best) {
        best = n;
        reference = a.digest;
      }
    }
  }
  int mismatches = 0;
  for (const Result& r : results) {
    mismatches += r.digest != reference ? 1 : 0;
  }
  return mismatches;
}

int self_test(const Config& cfg) {
  std::vector<std::uint64_t> digests;
  for (const Isa isa : kAllIsas) {
    if (!isa_supported(isa)) {
      std::printf("self-test isa=%s not supported here, skipped\n", isa_name(isa));
      continue;
    }
    const std::uint64_t d = compute(isa, cfg.iterations, cfg.seed);
    std::printf("self-test isa=%s digest=%016" PRIx64 "\n", isa_name(isa), d);
    std::fflush(stdout);
    digests.push_back(d);
  }
  int mismatches = 0;
  for (const std::uint64_t d : digests) {
    mismatches += d != (cfg.have_expect ? cfg.expect : digests[0]) ? 1 : 0;
  }
  std::printf("fp_stress: self-test, %zu paths, %d mismatches\n", digests.size(), mismatches);
  return mismatches == 0 ? kExitOk : kExitMismatch;
}

}  // namespace

int main(int argc, char** argv) {
  __builtin_cpu_init();
  Config cfg;
  const int parsed = parse_options(argc, argv, &cfg);
  if (parsed != 0) {
    return parsed < 0 ? kExitOk : parsed;
  }
  if (cfg.self_test) {
    return self_test(cfg);
  }
  std::vector<Result> results;
  const bool ok = run_all(cfg, &results);
  const std::size_t per_process = static_cast<std::size_t>(cfg.threads);
  for (std::size_t i = 0; i < results.size(); ++i) {
    if (results[i].valid) {
      std::printf("worker %zu.%zu isa=%s digest=%016" PRIx64 "\n", i / per_process, i % per_process,
                  isa_name(cfg.isa), results[i].digest);
    } else {
      std::printf("worker %zu.%zu isa=%s digest=none\n", i / per_process, i % per_process,
                  isa_name(cfg.isa));
    }
  }
  if (!ok) {
    std::printf("fp_stress: %zu workers, isa=%s, error: not every worker reported\n",
                results.size(), isa_name(cfg.isa));
    return kExitError;
  }
  const int mismatches = count_mismatches(cfg, results);
  std::printf("fp_stress: %zu workers, isa=%s, %d mismatches\n", results.size(), isa_name(cfg.isa),
              mismatches);
  return mismatches == 0 ? kExitOk : kExitMismatch;
}
