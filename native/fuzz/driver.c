/* Bounded deterministic driver for the fuzz targets when libFuzzer is not available (gcc builds). */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static uint64_t state = 0x9E3779B97F4A7C15ull;
static uint64_t next(void) { state ^= state << 13; state ^= state >> 7; state ^= state << 17; return state; }

int main(int argc, char **argv)
{
    long runs = argc > 1 ? strtol(argv[1], NULL, 10) : 20000;
    static uint8_t buf[1 << 14];
    /* Special float bit patterns mixed into random ones: NaN, Inf, -0, denormals, huge. */
    static const uint32_t specials[] = {0x7fc00000u, 0x7f800000u, 0xff800000u, 0x80000000u,
                                        0x00000001u, 0x7f7fffffu, 0xbf800000u, 0x3f800000u};
    for (long r = 0; r < runs; ++r) {
        size_t size = (size_t)(next() % sizeof buf);
        for (size_t i = 0; i < size; ++i) buf[i] = (uint8_t)next();
        for (size_t i = 4; i + 4 <= size; i += 4)
            if (next() % 4 == 0) memcpy(buf + i, &specials[next() % 8], 4);
        LLVMFuzzerTestOneInput(buf, size);
    }
    printf("fuzz: %ld runs, no crash\n", runs);
    return 0;
}
