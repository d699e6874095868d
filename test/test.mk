# Tests: CMocka unit tests (C), the Eigen oracle (C++), a tiny-capacity build of the core, the
# Monte Carlo consistency test, end-to-end and golden replay. `make test` runs them all through
# test/run_tests.sh, which ends with one line "N passed, N failed".

CMOCKA_CFLAGS = $(call need_pkg,cmocka)$(shell pkg-config --cflags cmocka)
CMOCKA_LIBS   = $(shell pkg-config --libs cmocka)
EIGEN_CFLAGS  = $(call need_pkg,eigen3)$(patsubst -I%,-isystem %,$(shell pkg-config --cflags eigen3))
TEST_CFLAGS   = -std=c11 -Wall -Wextra -Werror -Wno-unused-parameter -Wno-float-equal -D_DEFAULT_SOURCE -g

UNIT_TESTS := rng mat densekf map map3 dense joint checkpoint model model3 rate filter filter3 dense3 fastslam3 assoc3 motion3 starry sim sim3 svg log3 assoc resample fastslam2 log detect dataset smooth runner runner3 pipeline3 mapio conf can lcm socketcan
UNIT_BINS  := $(UNIT_TESTS:%=$(BUILD)/test/test_%)
TOOL_LIB_OBJ := $(filter-out $(BUILD)/tools/main.o,$(TOOL_OBJ))

# the core again with tiny capacities, to reach every pool-full path (the rule: CORE_CONFIGS in
# the Makefile)
TINY_DEFS := -DLSLAM_CHECKED -DLSLAM_MAX_PARTICLES=4 -DLSLAM_MAX_LANDMARKS=6 -DLSLAM_MAX_ACTIVE=2 -DLSLAM_MAX_OBS=4 \
             -DLSLAM_MAX_TENTATIVE=2 -DLSLAM_MAX_CANDIDATES=2 -DLSLAM_GRID_BUCKETS=8 -DLSLAM_SMOOTH_WINDOW=3 \
             -DLSLAM_SMOOTH_OBS=2
TINY_OBJ  := $(CORE_SRC:src/%.c=$(BUILD)/tiny/%.o)

$(BUILD)/test/test_tiny: test/test_tiny.c $(TINY_OBJ)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) -Isrc $(TEST_CFLAGS) $(TINY_DEFS) $(DEPFLAGS) $(CMOCKA_CFLAGS) $(filter %.c %.o,$^) $(CMOCKA_LIBS) -lm -o $@

# a program compiled with other capacities than the library it links: refused, not overrun
$(BUILD)/test/test_build: test/test_build.c $(LIB)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(TEST_CFLAGS) -DLSLAM_MAX_PARTICLES=10 $(DEPFLAGS) $(CMOCKA_CFLAGS) $< $(LIB) $(CMOCKA_LIBS) -lm -o $@

# a test program's own file compiled apart from its link, so that a change of the core (make
# mutants: one mutation at a time) relinks it without compiling it again
$(BUILD)/test/obj/%.o: test/%.c | $(LCMGEN_STAMP)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) -Isrc -Itools $(PORT_INC) -Iports/can $(TEST_CFLAGS) $(DEPFLAGS) $(CMOCKA_CFLAGS) $(LCM_CFLAGS) -c $< -o $@

$(BUILD)/test/obj/%.o: test/%.cpp
	@mkdir -p $(@D)
	$(CXX) $(CPPFLAGS) $(CXX_WARN) -O2 $(DEPFLAGS) $(EIGEN_CFLAGS) $(CMOCKA_CFLAGS) -c $< -o $@

# (kept after the link: make would delete them as intermediates of the pattern below)
.SECONDARY: $(UNIT_TESTS:%=$(BUILD)/test/obj/test_%.o)
$(BUILD)/test/test_%: $(BUILD)/test/obj/test_%.o $(LIB) $(PORT_LIB) $(TOOL_LIB_OBJ)
	@mkdir -p $(@D)
	$(CC) $< $(TOOL_LIB_OBJ) $(PORT_LIB) $(LIB) $(CMOCKA_LIBS) $(LCM_LIBS) -lm -lstdc++ -o $@

# the oracles read the weights before normalisation by wrapping lslam_pf_normalise
$(BUILD)/test/test_oracle $(BUILD)/test/test_oracle3: $(BUILD)/test/test_%: $(BUILD)/test/obj/test_%.o $(LIB)
	@mkdir -p $(@D)
	$(CXX) $< -Wl,--wrap=lslam_pf_normalise $(LIB) $(CMOCKA_LIBS) -lm -o $@

$(BUILD)/test/test_nees: test/test_nees.c $(LIB) $(PORT_LIB) $(TOOL_LIB_OBJ)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) -Isrc -Itools $(PORT_INC) $(TEST_CFLAGS) -O2 $(DEPFLAGS) $(CMOCKA_CFLAGS) $(LCM_CFLAGS) $< \
	  $(TOOL_LIB_OBJ) $(PORT_LIB) $(LIB) $(CMOCKA_LIBS) $(LCM_LIBS) -lm -lstdc++ -o $@

# the cheap unit tests again with AddressSanitizer and UBSan, the core compiled in with them
ASAN_FLAGS := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -O1 -g -DLSLAM_CHECKED
ASAN_TESTS := filter filter3 map3 dense3 fastslam3 assoc3 motion3 mapio checkpoint assoc resample fastslam2 detect tiny
ASAN_BINS  := $(ASAN_TESTS:%=$(BUILD)/asan/test_%)
ASAN_CORE_OBJ := $(CORE_SRC:src/%.c=$(BUILD)/asan-tool/core/%.o)

$(BUILD)/asan/test_tiny: test/test_tiny.c $(CORE_SRC)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) -Isrc $(TEST_CFLAGS) $(ASAN_FLAGS) $(TINY_DEFS) $(DEPFLAGS) $(CMOCKA_CFLAGS) $(filter %.c %.o,$^) $(CMOCKA_LIBS) -lm -o $@

# (the core's objects those of the sanitized tool below)
$(BUILD)/asan/test_%: test/test_%.c $(ASAN_CORE_OBJ)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) -Isrc -Itools $(TEST_CFLAGS) $(ASAN_FLAGS) $(DEPFLAGS) $(CMOCKA_CFLAGS) $< $(ASAN_CORE_OBJ) $(CMOCKA_LIBS) \
	  -lm -o $@

# the host tool with the sanitizers (core and tools), for test/cli.sh and test/tool_asan.sh:
# leaks and memory errors of the command-line paths fail the tests
ASAN_TOOL_OBJ := $(ASAN_CORE_OBJ) $(TOOL_SRC:tools/%.c=$(BUILD)/asan-tool/%.o) \
                 $(TOOL_CXX:tools/%.cpp=$(BUILD)/asan-tool/%.o) $(PORT_SRC:ports/%.c=$(BUILD)/asan-tool/ports/%.o) \
                 $(PORT_GEN_OBJ) $(LCMGEN_OBJ)
ASAN_BIN := $(BUILD)/asan/lslam

$(BUILD)/asan-tool/ports/%.o: ports/%.c $(LCMGEN_STAMP)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(PORT_INC) $(PORT_WARN) $(ASAN_FLAGS) $(LCM_CFLAGS) $(DEPFLAGS) -c $< -o $@

$(BUILD)/asan-tool/%.o: tools/%.c $(LCMGEN_STAMP)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) -Itools $(PORT_INC) $(TOOL_WARN) $(ASAN_FLAGS) $(TOOL_DEFS) $(LCM_CFLAGS) $(DEPFLAGS) -c $< -o $@

$(BUILD)/asan-tool/%.o: tools/%.cpp
	@mkdir -p $(@D)
	$(CXX) $(CPPFLAGS) -Itools $(CXX_WARN) $(ASAN_FLAGS) $(EIGEN_TOOL_CFLAGS) $(DEPFLAGS) -c $< -o $@

$(ASAN_BIN): $(ASAN_TOOL_OBJ)
	@mkdir -p $(@D)
	$(CXX) $(ASAN_FLAGS) $(filter %.o %.a,$^) $(LDFLAGS) $(LCM_LIBS) -lm -o $@

-include $(TINY_OBJ:.o=.d) $(wildcard $(BUILD)/test/*.d) $(wildcard $(BUILD)/test/obj/*.d) $(wildcard $(BUILD)/asan/*.d) \
         $(wildcard $(BUILD)/asan-tool/*.d) $(wildcard $(BUILD)/asan-tool/core/*.d) \
         $(wildcard $(BUILD)/asan-tool/ports/*/*.d) $(wildcard $(BUILD)/asan-tool/ports/*.d)

$(BUILD)/test/can_oracle: test/can_oracle.c $(PORT_LIB) $(LIB)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(PORT_INC) -Iports/can $(TEST_CFLAGS) $< $(PORT_LIB) $(LIB) -lm -o $@

$(BUILD)/test/lcmlog_count: test/lcmlog_count.c $(PORT_LIB)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(PORT_INC) $(TEST_CFLAGS) $(LCM_CFLAGS) $< $(PORT_LIB) $(LCM_LIBS) -lm -o $@

$(BUILD)/test/lcmlog_cut: test/lcmlog_cut.c
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(TEST_CFLAGS) $(LCM_CFLAGS) $< $(LCM_LIBS) -o $@

# libgpiod through fakes: the port's calls into it are wrapped (a binary of its own)
GPIO_WRAP := $(foreach f,chip_open_by_name chip_open chip_close chip_get_line line_request_output \
               line_request_rising_edge_events line_set_value line_event_get_fd line_event_read line_release,\
               -Wl,--wrap=gpiod_$(f))
$(BUILD)/test/test_gpio: test/test_gpio.c ports/linux/gpio.c ports/linux/gpio.h
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(PORT_INC) $(TEST_CFLAGS) $(CMOCKA_CFLAGS) test/test_gpio.c ports/linux/gpio.c $(GPIO_WRAP) \
	  $(CMOCKA_LIBS) $(shell pkg-config --libs libgpiod) -o $@

$(BUILD)/test/vcan_check: test/vcan_check.c $(PORT_LIB)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(PORT_INC) $(TEST_CFLAGS) $< $(PORT_LIB) -o $@

# the weights before normalisation, read by wrapping lslam_pf_normalise (a binary of its own)
$(BUILD)/test/test_weights: $(BUILD)/test/obj/test_weights.o $(LIB)
	@mkdir -p $(@D)
	$(CC) $< -Wl,--wrap=lslam_pf_normalise $(LIB) $(CMOCKA_LIBS) -lm -o $@

# make test: what a newcomer runs after the set-up command, in minutes - the unit-test programs
# (the exact oracles and the Monte Carlo consistency among them), the tiny-capacity and
# other-capacity builds, the layering, the mutation list's check, the ports against their
# independent implementations, LCM live in a network namespace, the install, the datasets'
# recipe, the end-to-end runs with their goldens, the command line's refusals, the quoted sizes.
# make check: the long checks CI runs beside it - the unit tests and the tool again under the
# sanitizers, the fuzzers, the firmware images on the emulated Cortex-M4F, real SocketCAN in a
# VM, valgrind, the soak, then the mutation audit (make mutants).
TEST_BINS  := $(UNIT_BINS) $(BUILD)/test/test_weights $(BUILD)/test/test_gpio $(BUILD)/test/test_tiny \
              $(BUILD)/test/test_build $(BUILD)/test/test_oracle $(BUILD)/test/test_oracle3 $(BUILD)/test/test_nees
TEST_SH    := test/deps.sh test/mutants_check.sh test/can.sh test/live.sh test/install.sh test/datasets.sh test/e2e.sh \
              test/cli.sh test/figures.sh
CHECK_SH   := test/exact.sh test/tool_asan.sh test/fuzz.sh test/firmware.sh test/vcan.sh test/memcheck.sh test/soak.sh

# make test builds what the tests need (test-build) with a job per core (TEST_JOBS) unless make
# was given -j itself, then runs the tests one after the other (the viewer's tests read the
# message types' Python code: make demo and make test, the README's path, do not build all);
# make check likewise (check-build)
TEST_JOBS ?= $(shell nproc 2>/dev/null || echo 2)
test-build: $(LIB) $(BIN) $(TEST_BINS) $(BUILD)/test/can_oracle $(BUILD)/test/lcmlog_count $(BUILD)/test/lcmlog_cut $(LCMGEN_PY_STAMP)
check-build: $(ASAN_BINS) $(ASAN_BIN) $(BUILD)/test/vcan_check
# (a sub-make only when the goal is alone: beside other goals it would build their files at
# the same time as the make above it)
JOBS_FLAG = $(if $(filter -j%,$(MAKEFLAGS)),,-j$(TEST_JOBS))
ifeq ($(MAKECMDGOALS),test)
TEST_PREBUILD = @$(MAKE) --no-print-directory $(JOBS_FLAG) test-build
else
TEST_PREBUILD =
test: test-build
endif
ifeq ($(MAKECMDGOALS),check)
CHECK_PREBUILD = @$(MAKE) --no-print-directory $(JOBS_FLAG) test-build check-build
else
CHECK_PREBUILD =
check: test-build check-build
endif
test:
	$(TEST_PREBUILD)
	LSLAM_DATA=$(LSLAM_DATA) BUILD=$(BUILD) sh test/run_tests.sh $(TEST_BINS) $(TEST_SH)
check:
	$(CHECK_PREBUILD)
	LSLAM_DATA=$(LSLAM_DATA) BUILD=$(BUILD) sh test/run_tests.sh $(ASAN_BINS) $(CHECK_SH)
	$(MAKE) --no-print-directory mutants
.PHONY: check check-build

# regenerate the golden trajectories of test/e2e.sh (only when a change is meant to move them)
golden: $(BIN)
	rm -rf $(BUILD)/golden-drive
	$(BIN) sim --scenario planar-paper --seed 7 --laps 1 --out $(BUILD)/golden-drive
	for f in lslam lslam-exact lslam-paper fastslam1 fastslam2; do \
	  $(BIN) run --filter $$f --particles 10 --seed 7 --trajectory test/golden/planar-paper-s7-$$f-n10.tum \
	    $(BUILD)/golden-drive >/dev/null 2>&1 || [ $$f = lslam-exact ] || exit 1; done
	LSLAM_DATA=$(LSLAM_DATA) $(BIN) run --dataset victoria-park --duration 120 --particles 10 --seed 1 \
	  --trajectory test/golden/victoria-park-120s-lslam-n10.tum >/dev/null
	LSLAM_DATA=$(LSLAM_DATA) $(BIN) run --dataset starry-night --filter lslam-exact --particles 10 --seed 1 --known-assoc \
	  --trajectory test/golden/starry-night-lslam-exact-n10-known.tum >/dev/null
	for f in "lslam --proposal 1" "lslam --proposal 0" fastslam1 fastslam2; do \
	  n=$$(echo $$f | sed 's/ --proposal /-p/'); \
	  $(BIN) run --scenario 3d-loop32 --sim-seed 1 --filter $$f --particles 10 --seed 1 \
	    --trajectory test/golden/3d-loop32-s1-$$n-n10.tum >/dev/null || exit 1; done
	rm -rf $(BUILD)/golden-robot
	$(BIN) sim --scenario planar-diffdrive --seed 7 --out $(BUILD)/golden-robot
	for f in lslam lslam-exact lslam-paper fastslam1 fastslam2; do \
	  $(BIN) run --filter $$f --particles 10 --seed 7 --trajectory test/golden/planar-diffdrive-s7-$$f-n10.tum \
	    $(BUILD)/golden-robot >/dev/null || exit 1; done
.PHONY: golden
