/* registry.h - the models of the model path: manifests NAME.json in the
 * directories of a colon-separated path, each added to the registry of
 * model.h next to the built-in models, with where it came from and a
 * digest that tells two versions of a model apart.
 *
 * The model path a program uses (model_path_choose): --model-path, else
 * the configuration key model_path, else $TSIMOA_MODEL_PATH, else the
 * installed directory TSIMOA_MODEL_DIR (PREFIX/share/tsimoa/models). An
 * empty entry ("mine:" or "::") stands for that installed directory.
 *
 * A manifest is read whole and checked before it is added: JSON syntax
 * (with line and column), fields and their types, the name (the file's
 * own, unique on the path: the first directory wins over a later one with
 * the same model, a different model of the same name is a problem), the
 * protocol (model/runner.h) and its settings - the program or library it
 * names must exist. A manifest with a problem is left out and the problem
 * kept, one message naming the file and the fix, for the program to show;
 * the other models load. The digest is the SHA-256 of the manifest's bytes
 * followed, for every file the protocol names (the library, the program
 * and the scripts of its command), by the file's name (relative to the
 * manifest's directory: the same model installed in another directory has
 * the same digest) and its bytes; a
 * built-in model's digest is the SHA-256 of its manifest as printed by
 * model_manifest_json and the program's version.
 *
 * Loading is done once at start-up, before any child is forked; the
 * registry is read-only afterwards. */
#ifndef TS_MODEL_REGISTRY_H
#define TS_MODEL_REGISTRY_H

#include "model/model.h"

#include <cjson/cJSON.h>
#include <stddef.h>

#define MODEL_DIGEST_HEX 65 /* 64 hex digits and the terminating NUL */

struct model_protocol;

/* Where a model from a manifest came from. */
typedef struct model_source {
    char *path;        /* the manifest file, as found on the path */
    char *dir;         /* its directory: the program's working directory */
    const struct model_protocol *proto;
    void *conf;        /* the protocol's parsed settings (its "run" object) */
    cJSON *run;        /* the manifest's "run" object, as given */
    char **files;      /* the files that make up the model (hashed) */
    size_t nfiles;
    char digest[MODEL_DIGEST_HEX];
} model_source;

/* The default installed directory (PREFIX/share/tsimoa/models). */
#ifndef TSIMOA_MODEL_DIR
#define TSIMOA_MODEL_DIR "/usr/local/share/tsimoa/models"
#endif

/* The path in effect from the command line (cli, NULL if not given) and
 * the configuration (conf, NULL or "" if not set), then the environment
 * and the default, as above. Returns a pointer to one of them or to a
 * static string; never NULL. */
const char *model_path_choose(const char *cli, const char *conf);

/* Load the registry: the built-in models plus every manifest on path
 * (model_path_choose's result; an empty entry is TSIMOA_MODEL_DIR; a
 * directory that does not exist is skipped, a file on the path is a
 * problem). Replaces what an earlier call loaded. Problems with single
 * manifests do not fail the load (model_registry_problem). Returns TS_OK,
 * or TS_ENOMEM with a message. */
int model_registry_load(const char *path, char *err, size_t errlen);

/* Free every model loaded from manifests (back to the built-ins). */
void model_registry_free(void);

/* The problems the last load found, one message each ("conf/models/x.json:
 * 3:14: ..."), in path order. */
size_t model_registry_nproblems(void);
const char *model_registry_problem(size_t i);

/* The path the last load searched, as given ("" for none). */
const char *model_registry_path(void);

/* The directories of that path that do not exist (skipped; a typo in
 * --model-path is then named by `tsimoa models` and the programs' start-up
 * lines), in path order; the installed TSIMOA_MODEL_DIR is never listed. */
size_t model_registry_nmissing(void);
const char *model_registry_missing(size_t i);

/* 64 lower-case hex digits of the model's digest. */
const char *model_digest(const model_t *m);

/* Where the model came from: its manifest file, or "built-in". */
const char *model_origin(const model_t *m);

/* Its protocol: "built-in", "plugin", "lines", "dakota", ... */
const char *model_protocol_name(const model_t *m);

/* The model as a manifest (the object a NAME.json holds: name, help,
 * inputs, outputs, statuses, run); a new cJSON object, NULL if out of
 * memory. A built-in model's run is {"protocol": "built-in"}. */
cJSON *model_manifest_json(const model_t *m);

/* For a protocol's parse(): name a file that makes up the model (hashed
 * into its digest). TS_OK or TS_ENOMEM. */
int model_source_add_file(model_source *src, const char *file);

/* Resolve a file name given in a manifest: absolute as it is, otherwise
 * relative to the manifest's directory. Writes into buf; TS_OK, or
 * TS_ELIMIT if it does not fit. */
int model_source_resolve(const model_source *src, const char *name, char *buf, size_t len);

#endif
