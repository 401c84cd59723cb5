/* main.c - `tsimoa-worker`: a worker host: forks N flying children. */
#include <stdio.h>
#include <string.h>

static void s_usage(FILE *f)
{
    fprintf(f,
            "usage: tsimoa-worker --broker tcp://HOST:PORT [-n N] [--config FILE]\n"
            "                     \n"
            "\n"
            "Forks N children that take jobs from the broker, fly their rows and send the\n"
            "results back.\n");
}

int main(int argc, char **argv)
{
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            s_usage(stdout);
            return 0;
        }
        if (strcmp(argv[i], "--version") == 0) {
            printf("tsimoa-worker %s\n", TSIMOA_VERSION);
            return 0;
        }
    }
    fprintf(stderr, "tsimoa-worker: not built yet\n");
    return 1;
}
