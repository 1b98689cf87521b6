# The flashed build's compilers: bare-metal AArch64 (Cortex-A53, the QEMU
# `virt` board), no operating system, no heap, no exceptions, no RTTI.
#
#   channel A's image: aarch64-linux-gnu-g++ used freestanding (Debian's
#                      cross compiler; its Linux defines are removed)
#   channel B's image: clang++ --target=aarch64-none-elf
#
# C library: picolibc for AArch64 (Debian picolibc-aarch64-linux-gnu). C++
# headers: libstdc++'s as configured for newlib (Debian
# libstdc++-arm-none-eabi-dev); only header-only parts are used, and their
# configuration is that of a bare-metal C library, which picolibc is. Nothing
# of libstdc++ is linked.
#
# Included by the top-level Makefile; every output goes under $(TARGET_OUT).

TARGET_OUT := build/target
PICOLIBC_A64 := /usr/lib/picolibc/aarch64-linux-gnu
TARGET_STDCXX_INC := /usr/include/newlib/c++/12.2.1
TARGET_GCC_INC := $(shell aarch64-linux-gnu-gcc -print-file-name=include 2>/dev/null)
TARGET_CLANG_INC := $(shell clang -print-resource-dir 2>/dev/null)/include
TARGET_LIBGCC := $(shell aarch64-linux-gnu-gcc -print-libgcc-file-name 2>/dev/null)

TARGET_GXX := aarch64-linux-gnu-g++
TARGET_GCC := aarch64-linux-gnu-gcc
TARGET_CLANGXX := clang++ --target=aarch64-none-elf
TARGET_CLANG := clang --target=aarch64-none-elf

# The C++ standard headers, then the compiler's own, then picolibc's.
TARGET_INC_CXX := -nostdinc -isystem $(TARGET_STDCXX_INC) -isystem $(TARGET_STDCXX_INC)/arm-none-eabi
TARGET_INC_TAIL := -isystem $(PICOLIBC_A64)/include -isystem /usr/include/eigen3 -I.

# Not Linux: Eigen and the headers must not take the host's paths (alloca, glibc).
TARGET_NOT_LINUX := -U__linux__ -U__linux -Ulinux -U__gnu_linux__ -U__unix__ -U__unix -Uunix

TARGET_ARCH := -mcpu=cortex-a53
# No fused multiply-add: AArch64 has the instruction and x86-64's baseline
# has not, so a fused a * b + c would be one rounding on the board and two on
# the host, where the checks are tested, replayed and compared. With it off,
# channel A's double arithmetic rounds as in its host build (channel B's long
# double is another format on each: docs/SAFETY.md section 7).
# -ffp-contract=off keeps the compilers from fusing. Eigen's NEON packets call
# vfmaq_f64 wherever __ARM_FEATURE_FMA is defined, whatever that flag says,
# so for g++ it is undefined: they then multiply and add apart, as its SSE2
# packets do on the host. That holds for C++ only (in C, GCC's arm_neon.h
# defines it again under its target pragma), and clang's arm_neon.h needs
# the macro; channel B's code does no Eigen arithmetic. Either way
# scripts/target-fma-check proves the libraries free of the instructions.
TARGET_FP := -ffp-contract=off
TARGET_FP_GXX := -U__ARM_FEATURE_FMA
TARGET_CODEGEN := -O2 -g -ffreestanding -fno-exceptions -fno-rtti -fno-threadsafe-statics \
                  -fno-use-cxa-atexit -fno-pic -ffunction-sections -fdata-sections \
                  -fstack-usage -fno-common $(TARGET_FP)
TARGET_WARNINGS := $(WARNINGS)
# Eigen: fixed-size matrices only; a dynamic allocation would be a bug.
TARGET_DEFINES := -DPLC_TARGET=1 -DEIGEN_NO_MALLOC -DEIGEN_NO_IO -DNDEBUG

TARGET_GXXFLAGS := -std=c++20 $(TARGET_ARCH) $(TARGET_CODEGEN) $(TARGET_FP_GXX) $(TARGET_WARNINGS) \
                   $(TARGET_NOT_LINUX) $(TARGET_DEFINES) -mno-outline-atomics -fno-pie \
                   $(TARGET_INC_CXX) -isystem $(TARGET_GCC_INC) $(TARGET_INC_TAIL)
TARGET_CLANGXXFLAGS := -std=c++20 $(TARGET_ARCH) $(TARGET_CODEGEN) $(TARGET_WARNINGS) \
                       $(TARGET_DEFINES) $(TARGET_INC_CXX) -isystem $(TARGET_CLANG_INC) \
                       $(TARGET_INC_TAIL)
# C (libccd, start-up helpers): the same discipline.
TARGET_CFLAGS_COMMON := -std=c11 $(TARGET_ARCH) -O2 -g -ffreestanding -fno-pic -ffunction-sections \
                        -fdata-sections -fstack-usage -fno-common $(TARGET_FP) \
                        -isystem $(PICOLIBC_A64)/include
TARGET_GCCFLAGS := $(TARGET_CFLAGS_COMMON) $(TARGET_NOT_LINUX) -mno-outline-atomics -fno-pie
TARGET_CLANGFLAGS := $(TARGET_CFLAGS_COMMON)

# Linking: lld for both images, picolibc's libc and libm, libgcc for the few
# helpers a compiler may call (128-bit arithmetic).
TARGET_LD := ld.lld
TARGET_LIBS := $(PICOLIBC_A64)/lib/libc.a $(PICOLIBC_A64)/lib/libm.a $(TARGET_LIBGCC)
