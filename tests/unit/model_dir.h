/* model_dir.h - the model tests' scratch model directory: s_dir, a
 * directory under $TMPDIR made for each test (s_setup) and removed with
 * the registry after it (s_teardown); s_write puts a file in it, s_lines a
 * "lines" model and its Python program, and s_problem_has looks for a
 * load problem naming both strings. Include after cmocka.h. */
#ifndef TS_TEST_MODEL_DIR_H
#define TS_TEST_MODEL_DIR_H

#include "model/registry.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static char s_dir[256];

static void s_write(const char *name, const char *text)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s", s_dir, name);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

static int s_setup(void **state)
{
    (void)state;
    snprintf(s_dir, sizeof s_dir, "%s/tsimoa-test-registry.XXXXXX",
             getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    return mkdtemp(s_dir) ? 0 : -1;
}

static int s_teardown(void **state)
{
    (void)state;
    char cmd[512];
    model_registry_free();
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", s_dir);
    return system(cmd) == 0 ? 0 : -1;
}

/* A lines model with inputs a, b, the outputs given, and a Python
 * program NAME.py whose answer for row n (from 1) with inputs a, b is the
 * expression ans (a string). */
static void s_lines(const char *name, const char *outputs, const char *ans, const char *extra)
{
    char text[4096], file[128];
    snprintf(text, sizeof text,
             "{ \"name\": \"%s\", \"help\": \"test\",\n"
             "  \"inputs\": [{\"name\": \"a\", \"default\": 1, \"min\": -10, \"max\": 10},\n"
             "             {\"name\": \"b\", \"unit\": \"m\", \"default\": 0}],\n"
             "  \"outputs\": [%s],\n"
             "  \"statuses\": [\"ok\", \"slow\"],\n"
             "  \"run\": {\"protocol\": \"lines\", \"command\": [\"python3\", \"%s.py\"]%s} }\n",
             name, outputs, name, extra);
    snprintf(file, sizeof file, "%s.json", name);
    s_write(file, text);
    snprintf(text, sizeof text,
             "import sys, time\n"
             "for n, line in enumerate(sys.stdin, 1):\n"
             "    a, b = map(float, line.split())\n"
             "    sys.stdout.write((%s) + '\\n')\n"
             "    sys.stdout.flush()\n", ans);
    snprintf(file, sizeof file, "%s.py", name);
    s_write(file, text);
}

static int s_problem_has(const char *a, const char *b)
{
    for (size_t i = 0; i < model_registry_nproblems(); i++)
        if (strstr(model_registry_problem(i), a) && (!b || strstr(model_registry_problem(i), b)))
            return 1;
    return 0;
}

#endif
