# C tests of the native core: `make test` (plain), `make sanitize` (ASan + UBSan),
# `make fuzz` (bounded fuzz run under the sanitizers; libFuzzer when clang is present).
CC ?= cc
CFLAGS_COMMON = -std=c99 -Wall -Wextra -Werror -Iinclude -g
SRC = $(wildcard src/*.c)
SAN = -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
BUILD = build-c
FUZZ_RUNS ?= 20000

.PHONY: test sanitize fuzz all clean
all: test sanitize fuzz

$(BUILD):
	mkdir -p $(BUILD)

$(BUILD)/test_vem: tests/test_vem.c $(SRC) include/vem.h | $(BUILD)
	$(CC) $(CFLAGS_COMMON) -O2 -o $@ tests/test_vem.c $(SRC) -lm

$(BUILD)/test_vem_san: tests/test_vem.c $(SRC) include/vem.h | $(BUILD)
	$(CC) $(CFLAGS_COMMON) -O1 $(SAN) -o $@ tests/test_vem.c $(SRC) -lm

$(BUILD)/fuzz_vem: fuzz/fuzz_vem.c fuzz/fuzz_driver.c $(SRC) include/vem.h | $(BUILD)
	if command -v clang >/dev/null 2>&1; then \
	  clang $(CFLAGS_COMMON) -O1 -fsanitize=fuzzer,address,undefined -o $@ fuzz/fuzz_vem.c $(SRC) -lm; \
	else \
	  $(CC) $(CFLAGS_COMMON) -O1 $(SAN) -o $@ fuzz/fuzz_vem.c fuzz/fuzz_driver.c $(SRC) -lm; \
	fi

test: $(BUILD)/test_vem
	./$(BUILD)/test_vem

sanitize: $(BUILD)/test_vem_san
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 ./$(BUILD)/test_vem_san

fuzz: $(BUILD)/fuzz_vem
	if command -v clang >/dev/null 2>&1; then \
	  ./$(BUILD)/fuzz_vem -runs=$(FUZZ_RUNS) -max_len=16384 -seed=1; \
	else \
	  ./$(BUILD)/fuzz_vem $(FUZZ_RUNS); \
	fi

clean:
	rm -rf $(BUILD)
