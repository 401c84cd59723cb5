/* main.c - `tsimoa-broker`: the experiment server's entry point. */
#include <stdio.h>
#include <string.h>

static void s_usage(FILE *f)
{
    fprintf(f,
            "usage: tsimoa-broker [--config FILE] [--clients ENDPOINT] [--workers ENDPOINT]\n"
            "                     [--db PATH]\n"
            "\n"
            "Stores studies, hands their rows as jobs to workers, stores every result and\n"
            "analyses finished studies.\n");
}

int main(int argc, char **argv)
{
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            s_usage(stdout);
            return 0;
        }
        if (strcmp(argv[i], "--version") == 0) {
            printf("tsimoa-broker %s\n", TSIMOA_VERSION);
            return 0;
        }
    }
    fprintf(stderr, "tsimoa-broker: not built yet\n");
    return 1;
}
