# lslam build. Targets:
#   make          static library build/lib/liblslam.a and the host tool build/bin/lslam
#   make test     build and run every test (unit, oracle, consistency, end-to-end, golden)
#   make bench    run the benchmarks (docs/RESULTS.md records their output)
#   make arm      compile the core for a Cortex-M4F and report its size (firmware config)
#   make lint     cppcheck on the core
#   make deps     the core's layering: no include from ports/ or tools/, no circle among its files
#   make demo     the README's default job: simulate planar-paper, run L-SLAM, draw a picture

CC      ?= cc
CXX     ?= c++
AR      ?= ar
BUILD   ?= build
OPT     ?= -O3
# where the tests find the downloaded datasets (empty: the tool's default, data/; docs/datasets.md)
LSLAM_DATA ?=

# the core gets the strictest flags; tools and tests a little less
CORE_WARN := -std=c11 -Wall -Wextra -Werror -Wpedantic -Wshadow -Wdouble-promotion -Wfloat-equal \
             -Wconversion -Wsign-conversion -Wcast-qual -Wstrict-prototypes -Wmissing-prototypes \
             -Wundef -Wvla
TOOL_WARN := -std=c11 -Wall -Wextra -Werror -Wshadow -Wno-unused-parameter
CXX_WARN  := -std=c++17 -Wall -Wextra -Werror -Wno-unused-parameter
CPPFLAGS  += -Iinclude
DEPFLAGS   = -MMD -MP

CORE_SRC := $(wildcard src/*.c)
CORE_OBJ := $(CORE_SRC:src/%.c=$(BUILD)/core/%.o)
LIB      := $(BUILD)/lib/liblslam.a

TOOL_SRC := $(wildcard tools/*.c)
TOOL_CXX := $(wildcard tools/*.cpp)
TOOL_OBJ := $(TOOL_SRC:tools/%.c=$(BUILD)/tools/%.o) $(TOOL_CXX:tools/%.cpp=$(BUILD)/tools/%.o)
BIN      := $(BUILD)/bin/lslam

# pkg-config lookups must fail loudly (a failed $(shell) is silent)
define need_pkg
$(if $(shell pkg-config --exists $(1) && echo ok),,$(error pkg-config cannot find '$(1)': run the set-up command of README.md (apt-get install ...)))
endef

.PHONY: all test bench arm lint deps demo clean sizes

all: $(LIB) $(BIN)

$(BUILD)/core/%.o: src/%.c
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(CORE_WARN) $(OPT) $(DEPFLAGS) -c $< -o $@

$(LIB): $(CORE_OBJ)
	@mkdir -p $(@D)
	$(AR) rcs $@ $^

# the tools find the configuration files of data/ here unless $$LSLAM_CONFIG_DIR says otherwise
DATADIR ?= $(abspath data)
TOOL_DEFS = -D_DEFAULT_SOURCE -DLSLAM_DATADIR='"$(DATADIR)"'

$(BUILD)/tools/%.o: tools/%.c
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) -Itools $(TOOL_WARN) $(OPT) $(TOOL_DEFS) $(DEPFLAGS) -c $< -o $@

# the evaluation's alignment uses Eigen (host side only, never in the core). GCC 12 reports
# false stringop-overread / maybe-uninitialized warnings in Eigen's inlined SSE code at -O3
# (umeyama's 2-vectors); they are switched off for these files only.
EIGEN_TOOL_CFLAGS = $(patsubst -I%,-isystem %,$(shell pkg-config --cflags eigen3)) -Wno-stringop-overread \
                    -Wno-maybe-uninitialized
$(BUILD)/tools/%.o: tools/%.cpp
	@mkdir -p $(@D)
	$(call need_pkg,eigen3)
	$(CXX) $(CPPFLAGS) -Itools $(CXX_WARN) $(OPT) $(EIGEN_TOOL_CFLAGS) $(DEPFLAGS) -c $< -o $@

$(BIN): $(TOOL_OBJ) $(LIB)
	@mkdir -p $(@D)
	$(CXX) $(TOOL_OBJ) $(LIB) $(LDFLAGS) -lm -o $@

include test/test.mk

# ---- Cortex-M4F: the core must always build for firmware (notes/platform.md) -------------
ARM_CC    ?= arm-none-eabi-gcc
ARM_FLAGS := -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -O2 -ffunction-sections \
             -fdata-sections -fno-math-errno -std=c11 -Wall -Wextra -Werror -Wdouble-promotion \
             -Wconversion -Wshadow -DLSLAM_USER_CONFIG='"lslam_user_config.h"' -Iports/cortex-m4
ARM_OBJ   := $(CORE_SRC:src/%.c=$(BUILD)/arm/%.o)

$(BUILD)/arm/%.o: src/%.c
	@mkdir -p $(@D)
	$(ARM_CC) $(CPPFLAGS) $(ARM_FLAGS) $(DEPFLAGS) -c $< -o $@

$(BUILD)/arm/firmware.elf: $(ARM_OBJ) ports/cortex-m4/main.c
	$(ARM_CC) $(CPPFLAGS) $(ARM_FLAGS) --specs=nano.specs --specs=nosys.specs -Wl,--gc-sections \
	  ports/cortex-m4/main.c $(ARM_OBJ) -lm -o $@

arm: $(BUILD)/arm/firmware.elf
	arm-none-eabi-size $(ARM_OBJ) $(BUILD)/arm/firmware.elf
	@arm-none-eabi-nm -S -t d $(BUILD)/arm/firmware.elf | awk '/g_filter/ { printf "firmware filter state (16 particles x 128 landmarks): %d bytes\n", $$2 }'

lint:
	cppcheck -q --enable=warning,style,performance,portability --error-exitcode=1 --std=c11 \
	  --inline-suppr -ULSLAM_USER_CONFIG -Iinclude src

deps: $(LIB)
	BUILD=$(BUILD) sh test/deps.sh

demo: $(BIN)
	$(BIN) demo --out $(BUILD)/demo

sizes: $(BIN)
	$(BIN) sizes

clean:
	rm -rf $(BUILD)

-include $(CORE_OBJ:.o=.d) $(TOOL_OBJ:.o=.d) $(ARM_OBJ:.o=.d)
