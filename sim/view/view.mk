# plc-view (sim/view/): the cell seen from the bus, a local web page
# (docs/VIEW.md). A host tool: the full language (cpp-httplib throws), on the
# simulator's kinematics and geometry (libsim, KDL) and the project's
# decoders and log reader.
#   build/bin/plc-view      the program
#   build/lib/libview.a     its data model (timeline, JSON, recordings): for
#                           the program and the unit suites tests/unit/test_view_*
# cpp-httplib is Debian's compiled build (libcpp-httplib-dev): its pkg-config
# flags select the same features the library was built with.

VIEW_SRC := $(filter-out sim/view/view_main.cpp sim/view/server.cpp,$(wildcard sim/view/*.cpp))
VIEW_OBJ := $(call obj_of,$(VIEW_SRC))
VIEW_APP_OBJ := $(call obj_of,sim/view/view_main.cpp sim/view/server.cpp)
LIB_VIEW := $(LIB)/libview.a
VIEW_APP := $(BIN)/plc-view
HTTPLIB_CFLAGS := $(shell pkg-config --cflags cpp-httplib 2>/dev/null)
HTTPLIB_LIBS := $(shell pkg-config --libs cpp-httplib 2>/dev/null || echo -lcpp-httplib)

all: $(VIEW_APP)

# More specific than the simulator's $(OBJ)/sim/%.o: no -fno-exceptions here.
$(OBJ)/sim/view/%.o: sim/view/%.cpp
	@mkdir -p $(@D)
	@echo "  CXX_A $@"
	$(Q)$(CXX_A) $(CPPFLAGS) $(HTTPLIB_CFLAGS) $(CXXFLAGS) -pthread -c $< -o $@

$(LIB_VIEW): $(VIEW_OBJ)
	@mkdir -p $(@D)
	@echo "  AR    $@"
	$(Q)rm -f $@ && ar rcs $@ $^

$(VIEW_APP): $(VIEW_APP_OBJ) $(LIB_VIEW) $(LIB_SIM) $(LIB_TOOLS) $(PROJECT_LIBS)
	@mkdir -p $(@D)
	@echo "  LD    $@"
	$(Q)$(CXX_A) $(LDFLAGS) -pthread $(VIEW_APP_OBJ) $(LIB_VIEW) $(LIB_SIM) $(LIB_TOOLS) $(PROJECT_LIBS) \
	  $(LDLIBS) $(SIM_LDLIBS) $(HTTPLIB_LIBS) -o $@

# The view's unit suites link libview before the libraries it uses (the
# suites' own rule puts LDLIBS last: the libraries are named again there).
VIEW_TESTS := $(filter $(TESTBIN)/test_view_%,$(TESTS))
$(VIEW_TESTS): $(LIB_VIEW)
$(VIEW_TESTS): LDLIBS := $(LIB_VIEW) $(LIB_SIM) $(LIB_TOOLS) $(PROJECT_LIBS) $(LDLIBS)
