/* cmd_keygen.c - `tsimoa keygen`: write a CurveZMQ key pair as NAME.key
 * (secret, mode 0600) and NAME.pub (public, 0644); formats in proto/keys.h. */
#include "client/commands.h"

#include "base/err.h"
#include "proto/keys.h"

#include <cjson/cJSON.h>
#include <stdio.h>
#include <string.h>

static void s_usage(FILE *f)
{
    fprintf(f,
            "usage: tsimoa keygen [--dir DIR] [--force] NAME\n"
            "\n"
            "Write a CurveZMQ key pair: DIR/NAME.key (the secret key, mode 0600) and\n"
            "DIR/NAME.pub (the public key, mode 0644). DIR defaults to the current\n"
            "directory; existing files are kept unless --force is given.\n"
            "\n"
            "The broker takes its own .key (curve_secret_key in broker.conf) and the\n"
            "workers' and clients' .pub files, concatenated into the allow-lists\n"
            "(curve_allow_workers, curve_allow_clients). A worker or client takes its\n"
            "own .key and the broker's .pub. Secret keys are read only from files\n"
            "that group and others cannot read, never from the command line.\n");
}

int cmd_keygen(int argc, char **argv, const cli_global *g)
{
    char err[TS_ERRLEN], kpath[4096], ppath[4096];
    const char *dir = ".", *name = NULL;
    keys_pair kp;
    int force = 0, rc;

    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            s_usage(stdout);
            return TS_EXIT_OK;
        } else if (strcmp(argv[i], "--dir") == 0) {
            if (i + 1 >= argc) {
                fprintf(stderr, "tsimoa keygen: --dir needs a value (e.g. --dir /etc/tsimoa)\n");
                return TS_EXIT_USAGE;
            }
            dir = argv[++i];
            if (!*dir) { /* "--dir $UNSET": not the current directory unasked */
                fprintf(stderr, "tsimoa keygen: --dir needs a directory (got an empty one; "
                                "leave --dir out for the current directory)\n");
                return TS_EXIT_USAGE;
            }
        } else if (strcmp(argv[i], "--force") == 0) {
            force = 1;
        } else if (argv[i][0] == '-') {
            fprintf(stderr, "tsimoa keygen: unknown option '%s' (try 'tsimoa keygen --help')\n",
                    argv[i]);
            return TS_EXIT_USAGE;
        } else if (!name) {
            name = argv[i];
        } else {
            fprintf(stderr, "tsimoa keygen: one NAME only (got '%s' and '%s')\n", name, argv[i]);
            return TS_EXIT_USAGE;
        }
    }
    if (!name) {
        fprintf(stderr, "tsimoa keygen: give the key's NAME, e.g. 'tsimoa keygen broker'\n");
        return TS_EXIT_USAGE;
    }
    if ((rc = keys_make_pair(&kp, err, sizeof err)) ||
        (rc = keys_write_pair(&kp, dir, name, force, kpath, ppath, sizeof kpath, err, sizeof err))) {
        memset(&kp, 0, sizeof kp);
        fprintf(stderr, "tsimoa keygen: %s\n", err);
        return rc == TS_EINVAL ? TS_EXIT_USAGE : TS_EXIT_FAIL;
    }
    if (g && g->json) {
        cJSON *o = cJSON_CreateObject();
        char *s;
        cJSON_AddStringToObject(o, "name", name);
        cJSON_AddStringToObject(o, "public_key", kp.public_key);
        cJSON_AddStringToObject(o, "secret_file", kpath);
        cJSON_AddStringToObject(o, "public_file", ppath);
        s = cJSON_PrintUnformatted(o);
        if (s)
            printf("%s\n", s);
        cJSON_free(s);
        cJSON_Delete(o);
    } else {
        printf("secret key: %s (mode 0600, keep it private)\n", kpath);
        printf("public key: %s\n", ppath);
        printf("public-key = %s\n", kp.public_key);
    }
    memset(&kp, 0, sizeof kp);
    return TS_EXIT_OK;
}
