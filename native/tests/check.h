/* check.h — the assertion and the summary line every standalone C test program shares (the
 * pytest runner, tests/test_native_c.py, reads " 0 failed" from that line). Included once, by
 * the one test source of each program. */
#ifndef VEM_TEST_CHECK_H
#define VEM_TEST_CHECK_H

#include <stdio.h>

static int failures = 0;
static int checks = 0;

#define CHECK(cond) do { ++checks; if (!(cond)) { ++failures; \
    fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); } } while (0)

/* Prints "<name>: P passed, F failed"; returns the program's exit status. */
static int check_summary(const char *name)
{
    printf("%s: %d passed, %d failed\n", name, checks - failures, failures);
    return failures ? 1 : 0;
}

#endif
