# The flashed build's libraries (included by the Makefile after toolchain.mk):
#
#   build/target/libccd-b.a   libccd's MPR for channel B's image (TARGET_CLANG),
#                             from Debian's source package, fetched by the build
#   build/target/include/ccd  libccd's headers for the target (config.h: double)
#   build/target/libplc-a.a   channel A's image: can_protocol, hal/can_port,
#                             the engine, the voter, the adapters and channel A,
#                             all by TARGET_GXX (objects under obj-a/)
#   build/target/libplc-b.a   the same with channel B, all by TARGET_CLANGXX
#                             (objects under obj-b/)
#
# `make target-libs` builds the three. Every object leaves a .su (stack usage)
# next to it, channel A's a .ci (gcc's call graph) too: scripts/stack-usage
# reads them. scripts/target-symbols-check refuses any heap or exception
# symbol in the libraries, scripts/target-fma-check any fused multiply-add
# (each library is checked as it is made). Every object is remade when the
# target's flags (toolchain.mk) change.
#
# Tools beyond the compilers: apt-get and dpkg-source (dpkg-dev), GNU ld for
# the relocatable link (binutils-aarch64-linux-gnu), llvm-ar, llvm-nm and
# llvm-objcopy (llvm).

.PHONY: target-libs

TARGET_APT := $(TARGET_OUT)/apt
TARGET_SRCDIR := $(TARGET_OUT)/src
TARGET_INCLUDE := $(TARGET_OUT)/include
TARGET_LIBCCD := $(TARGET_OUT)/libccd-b.a
TARGET_LIBPLC_A := $(TARGET_OUT)/libplc-a.a
TARGET_LIBPLC_B := $(TARGET_OUT)/libplc-b.a

target-libs: $(TARGET_LIBCCD) $(TARGET_LIBPLC_A) $(TARGET_LIBPLC_B)

# ---------------------------------------------------------------- libccd
# apt-get with a source list and state of the project's own (nothing of the
# host's apt configuration is read or changed); the download is verified by
# apt against the signed Release file of bookworm.
LIBCCD_DIR := $(TARGET_SRCDIR)/libccd
LIBCCD_OBJ_DIR := $(TARGET_OUT)/obj-ccd
LIBCCD_UNITS := ccd mpr polytope support vec3
LIBCCD_OBJ := $(patsubst %,$(LIBCCD_OBJ_DIR)/%.o,$(LIBCCD_UNITS))
LIBCCD_HEADERS := ccd.h ccd_export.h compiler.h quat.h vec3.h
TARGET_APT_OPTS = -o Dir::Etc::SourceList=$(abspath $(TARGET_APT))/sources.list \
                  -o Dir::Etc::SourceParts=/dev/null \
                  -o Dir::State::Lists=$(abspath $(TARGET_APT))/lists \
                  -o Dir::Cache=$(abspath $(TARGET_APT))/cache \
                  -o APT::Sandbox::User=$$(id -un)

$(TARGET_APT)/updated.stamp:
	@mkdir -p $(TARGET_APT)/lists/partial $(TARGET_APT)/cache/archives/partial
	@echo "  APT   $(TARGET_APT) (bookworm sources index)"
	$(Q)echo 'deb-src http://deb.debian.org/debian bookworm main' > $(TARGET_APT)/sources.list
	$(Q)apt-get -qq --error-on=any $(TARGET_APT_OPTS) update >$(TARGET_APT)/update.log 2>&1 || \
	  { cat $(TARGET_APT)/update.log >&2; \
	    echo "target-libs: cannot fetch Debian's bookworm source index from deb.debian.org" \
	         "(is the network reachable?); libccd for the target is built from its Debian" \
	         "source package" >&2; exit 1; }
	$(Q)touch $@

# dpkg-source --no-check: apt has verified every file's hash against the
# signed index; the .dsc's own signature needs the uploader's key, which is
# in no installed keyring.
$(LIBCCD_DIR)/.stamp: $(TARGET_APT)/updated.stamp
	@echo "  SRC   $(LIBCCD_DIR) (apt-get source libccd)"
	$(Q)rm -rf $(TARGET_SRCDIR)/dl $(LIBCCD_DIR) && mkdir -p $(TARGET_SRCDIR)/dl
	$(Q)cd $(TARGET_SRCDIR)/dl && apt-get -qq $(TARGET_APT_OPTS) source --download-only libccd \
	  >download.log 2>&1 || \
	  { cat download.log >&2; \
	    echo "target-libs: cannot download libccd's source package from deb.debian.org" \
	         "(is the network reachable?)" >&2; exit 1; }
	$(Q)dpkg-source -q --no-check -x $(TARGET_SRCDIR)/dl/libccd_*.dsc $(LIBCCD_DIR) >/dev/null
	$(Q)found=$$(cd $(LIBCCD_DIR)/src && echo *.c); \
	  [ "$$found" = "$(patsubst %,%.c,$(LIBCCD_UNITS))" ] || \
	  { echo "target-libs: libccd's src/*.c are '$$found', libs.mk expects" \
	         "'$(patsubst %,%.c,$(LIBCCD_UNITS))'" >&2; exit 1; }
	$(Q)touch $@

# The headers as installed, config.h as its CMake template would write it for
# double precision (Debian's host libccd is double: /usr/include/ccd/config.h).
$(TARGET_INCLUDE)/ccd/.stamp: $(LIBCCD_DIR)/.stamp
	@mkdir -p $(@D)
	@echo "  HDR   $(@D)"
	$(Q)cp $(patsubst %,$(LIBCCD_DIR)/src/ccd/%,$(LIBCCD_HEADERS)) $(@D)/
	$(Q)printf '%s\n' '#ifndef __CCD_CONFIG_H__' '#define __CCD_CONFIG_H__' '' \
	  '/* #undef CCD_SINGLE */' '#define CCD_DOUBLE' '' '#endif /* __CCD_CONFIG_H__ */' \
	  > $(@D)/config.h
	$(Q)touch $@

# Third-party C, compiled as upstream writes it: the project's warning set is
# not applied (libccd has unused parameters), but nothing may warn by default.
$(LIBCCD_OBJ): $(LIBCCD_OBJ_DIR)/%.o: $(TARGET_INCLUDE)/ccd/.stamp firmware/target/toolchain.mk
	@mkdir -p $(@D)
	@echo "  CC_B  $@"
	$(Q)$(TARGET_CLANG) $(TARGET_CLANGFLAGS) -Werror -DCCD_STATIC_DEFINE -I$(TARGET_INCLUDE) \
	  -I$(LIBCCD_DIR)/src -c $(LIBCCD_DIR)/src/$*.c -o $@

# Only MPR goes into the library. GJK/EPA (ccd.c, polytope.c) allocate with
# realloc and free; of ccd.c, MPR needs only ccdFirstDirDefault (CCD_INIT's
# first direction). So: one relocatable object of the malloc-free units and
# that function (GNU ld's -r --gc-sections, rooted at their global symbols),
# with the undefined symbols only the collected code named stripped; then the
# library is checked for heap symbols. A later use of GJK fails to link.
$(LIBCCD_OBJ_DIR)/ccd-mpr.o: $(LIBCCD_OBJ) scripts/target-symbols-check
	@echo "  LD -r $@"
	$(Q)roots=$$(llvm-nm -g --defined-only $(patsubst %,$(LIBCCD_OBJ_DIR)/%.o,mpr support vec3) \
	  | awk 'NF == 3 {print "-u " $$3}'); \
	  aarch64-linux-gnu-ld -r --gc-sections $$roots -u ccdFirstDirDefault \
	    $(patsubst %,$(LIBCCD_OBJ_DIR)/%.o,ccd mpr support vec3) -o $@.gc
	$(Q)llvm-objcopy $$(llvm-nm -u $@.gc | awk '{print "--strip-unneeded-symbol=" $$2}') \
	  $@.gc $@ && rm -f $@.gc
	$(Q)cat $(patsubst %,$(LIBCCD_OBJ_DIR)/%.su,ccd mpr support vec3) > $(@:.o=.su)

$(TARGET_LIBCCD): $(LIBCCD_OBJ_DIR)/ccd-mpr.o scripts/target-fma-check
	@echo "  AR    $@"
	$(Q)rm -f $@ && llvm-ar rcs $@ $<
	$(Q)scripts/target-symbols-check $@ >/dev/null || \
	  { scripts/target-symbols-check $@; rm -f $@; exit 1; }
	$(Q)scripts/target-fma-check $@ || { rm -f $@; exit 1; }

# ---------------------------------------------------------------- the images' code
# What a flashed front end runs (hal/can_port.cpp is the board library's):
# no socketcan, no Linux clock, no virtual bus,
# no virtual PLC (the host's test rig), no cell reader (the parameter image
# replaces it).
TARGET_COMMON_SRC := $(wildcard can_protocol/*.cpp) \
                     firmware/engine/cycle_engine.cpp firmware/engine/cycle_assembly.cpp \
                     firmware/engine/peer_link.cpp $(wildcard firmware/voter/*.cpp) \
                     firmware/adapt/channel_adapters.cpp
TARGET_A_SRC := $(TARGET_COMMON_SRC) firmware/adapt/channel_adapters_a.cpp \
                firmware/adapt/channel_core_a.cpp firmware/adapt/channel_verdict_a.cpp \
                $(wildcard channel_a/*.cpp)
TARGET_B_SRC := $(TARGET_COMMON_SRC) firmware/adapt/channel_adapters_b.cpp \
                firmware/adapt/channel_core_b.cpp firmware/adapt/channel_verdict_b.cpp \
                $(wildcard channel_b/*.cpp)
TARGET_A_OBJ := $(patsubst %.cpp,$(TARGET_OUT)/obj-a/%.o,$(TARGET_A_SRC))
TARGET_B_OBJ := $(patsubst %.cpp,$(TARGET_OUT)/obj-b/%.o,$(TARGET_B_SRC))

# gcc's call graph with the frames (.ci next to the .o) for scripts/stack-usage.
$(TARGET_OUT)/obj-a/%.o: %.cpp firmware/target/toolchain.mk
	@mkdir -p $(@D)
	@echo "  TGT_A $@"
	$(Q)$(TARGET_GXX) $(TARGET_GXXFLAGS) -fcallgraph-info=su -MMD -MP -c $< -o $@

# Channel B's proximity includes <ccd/ccd.h>: the target's copy, not the host's.
$(TARGET_OUT)/obj-b/%.o: %.cpp firmware/target/toolchain.mk | $(TARGET_INCLUDE)/ccd/.stamp
	@mkdir -p $(@D)
	@echo "  TGT_B $@"
	$(Q)$(TARGET_CLANGXX) $(TARGET_CLANGXXFLAGS) -isystem $(TARGET_INCLUDE) -MMD -MP -c $< -o $@

$(TARGET_LIBPLC_A): $(TARGET_A_OBJ) scripts/target-symbols-check scripts/target-fma-check
	@echo "  AR    $@"
	$(Q)rm -f $@ && aarch64-linux-gnu-ar rcs $@ $(TARGET_A_OBJ)
	$(Q)scripts/target-symbols-check $@ >/dev/null || \
	  { scripts/target-symbols-check $@; rm -f $@; exit 1; }
	$(Q)scripts/target-fma-check $@ || { rm -f $@; exit 1; }

$(TARGET_LIBPLC_B): $(TARGET_B_OBJ) scripts/target-symbols-check scripts/target-fma-check
	@echo "  AR    $@"
	$(Q)rm -f $@ && llvm-ar rcs $@ $(TARGET_B_OBJ)
	$(Q)scripts/target-symbols-check $@ >/dev/null || \
	  { scripts/target-symbols-check $@; rm -f $@; exit 1; }
	$(Q)scripts/target-fma-check $@ || { rm -f $@; exit 1; }

-include $(TARGET_A_OBJ:.o=.d) $(TARGET_B_OBJ:.o=.d)
