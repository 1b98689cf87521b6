# The CAN fault injector, included by the top-level Makefile
# after its own rules. Targets:
#   $(BIN)/can-inject        the program (tests/inject/can_inject.cpp), part of `all`
#   $(LIB)/libinject.a       its logic (every other tests/inject/*.cpp), which
#                            the unit suite $(TESTBIN)/test_injector links too
# Objects come from the Makefile's $(OBJ)/tests/%.o rule (full C++, the
# project's warnings). The injector may use can_protocol and hal (a test tool
# re-encodes frames with the protocol's own functions).

INJECT_MAIN_SRC := tests/inject/can_inject.cpp
INJECT_LIB_SRC := $(filter-out $(INJECT_MAIN_SRC),$(wildcard tests/inject/*.cpp))
INJECT_LIB_OBJ := $(call obj_of,$(INJECT_LIB_SRC))
INJECT_MAIN_OBJ := $(call obj_of,$(INJECT_MAIN_SRC))
LIB_INJECT := $(LIB)/libinject.a
INJECT_APP := $(BIN)/can-inject

all: $(INJECT_APP)

$(LIB_INJECT): $(INJECT_LIB_OBJ)
	@mkdir -p $(@D)
	@echo "  AR    $@"
	$(Q)rm -f $@ && ar rcs $@ $^

$(INJECT_APP): $(INJECT_MAIN_OBJ) $(LIB_INJECT) $(PROJECT_LIBS)
	@mkdir -p $(@D)
	@echo "  LD    $@"
	$(Q)$(CXX_A) $(LDFLAGS) $< $(LIB_INJECT) $(PROJECT_LIBS) $(LDLIBS) -o $@

# The unit suite is linked by the Makefile's $(TESTS) rule, whose libraries
# come before $(LDLIBS): libinject.a goes in front of LDLIBS, followed by the
# project libraries it needs (an archive only resolves what precedes it).
# Target-specific, so no other binary sees it.
$(TESTBIN)/test_injector: $(LIB_INJECT)
$(TESTBIN)/test_injector: LDLIBS := $(LIB_INJECT) $(PROJECT_LIBS) $(LDLIBS)
