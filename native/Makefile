# C tests of the native core. Every tests/test_*.c is one standalone program; every
# fuzz/fuzz_*.c is one fuzz target (LLVMFuzzerTestOneInput).
#   make test       plain -O2 build of each test program, all run
#   make sanitize   the same under ASan + UBSan
#   make fuzz       bounded fuzz run of each target under ASan + UBSan (libFuzzer when clang
#                   is present, else fuzz/driver.c, a deterministic random driver, with gcc)
#   make shared     build-c/libvem.so: the C API as a shared library (what the ctypes binding
#                   loads; scripts/extension_wheels.py cross-builds the same for every platform)
CC ?= cc
CFLAGS_BASE = -std=c99 -Wall -Wextra -Werror -ffp-contract=off -Iinclude -g
CFLAGS_COMMON = $(CFLAGS_BASE) -DVEM_STATIC
SRC = $(wildcard src/*.c)
HDR = $(wildcard include/*.h src/*.h tests/*.h)
SAN = -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
BUILD = build-c
FUZZ_RUNS ?= 20000
TESTS = $(patsubst tests/%.c,%,$(wildcard tests/test_*.c))
FUZZERS = $(patsubst fuzz/%.c,%,$(wildcard fuzz/fuzz_*.c))
HAVE_CLANG := $(shell command -v clang >/dev/null 2>&1 && echo 1)

.PHONY: test sanitize fuzz shared all clean
all: test sanitize fuzz

$(BUILD)/%.plain: tests/%.c $(SRC) $(HDR)
	@mkdir -p $(BUILD)
	$(CC) $(CFLAGS_COMMON) -O2 -o $@ $< $(SRC) -lm

$(BUILD)/%.san: tests/%.c $(SRC) $(HDR)
	@mkdir -p $(BUILD)
	$(CC) $(CFLAGS_COMMON) -O1 $(SAN) -o $@ $< $(SRC) -lm

ifeq ($(HAVE_CLANG),1)
$(BUILD)/%.fuzz: fuzz/%.c $(SRC) $(HDR)
	@mkdir -p $(BUILD)
	clang $(CFLAGS_COMMON) -O1 -fsanitize=fuzzer,address,undefined -o $@ $< $(SRC) -lm
FUZZ_ARGS = -runs=$(FUZZ_RUNS) -max_len=16384 -seed=1
else
$(BUILD)/%.fuzz: fuzz/%.c fuzz/driver.c $(SRC) $(HDR)
	@mkdir -p $(BUILD)
	$(CC) $(CFLAGS_COMMON) -O1 $(SAN) -o $@ $< fuzz/driver.c $(SRC) -lm
FUZZ_ARGS = $(FUZZ_RUNS)
endif

$(BUILD)/libvem.so: $(SRC) $(HDR)
	@mkdir -p $(BUILD)
	$(CC) $(CFLAGS_BASE) -O3 -fPIC -shared -fvisibility=hidden -fno-strict-aliasing -DVEM_BUILD_SHARED -o $@ $(SRC) -lm

shared: $(BUILD)/libvem.so

test: $(addprefix $(BUILD)/,$(addsuffix .plain,$(TESTS)))
	@set -e; for t in $^; do echo "== $$t"; ./$$t; done

sanitize: $(addprefix $(BUILD)/,$(addsuffix .san,$(TESTS)))
	@set -e; for t in $^; do echo "== $$t"; \
	  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 ./$$t; done

fuzz: $(addprefix $(BUILD)/,$(addsuffix .fuzz,$(FUZZERS)))
	@set -e; for t in $^; do echo "== $$t"; ./$$t $(FUZZ_ARGS); done

clean:
	rm -rf $(BUILD)
