/* scratch_store.h - the store tests' scratch store: s_path, a store under
 * /tmp named after the test and the process (s_scratch_path), and
 * s_teardown, a cmocka teardown that removes it and the files beside it
 * (-wal, -shm and the result files' directory PATH.rows); the tests' setup
 * calls it too, before each test. Include after cmocka.h. */
#ifndef TS_TEST_SCRATCH_STORE_H
#define TS_TEST_SCRATCH_STORE_H

#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

static char s_path[256];

/* s_path = /tmp/tsimoa-test-NAME-PID.db */
static void s_scratch_path(const char *name)
{
    snprintf(s_path, sizeof s_path, "/tmp/tsimoa-test-%s-%d.db", name, (int)getpid());
}

static int s_teardown(void **state)
{
    (void)state;
    char p[300];
    snprintf(p, sizeof p, "rm -rf '%s.rows'", s_path);
    assert_int_equal(system(p), 0);
    unlink(s_path);
    snprintf(p, sizeof p, "%s-wal", s_path);
    unlink(p);
    snprintf(p, sizeof p, "%s-shm", s_path);
    unlink(p);
    return 0;
}

#endif
