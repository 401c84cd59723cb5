/* model.h - the models a row can name, with their inputs, outputs and the
 * function that flies one row.
 *
 * A model is a constant table: named real inputs with units and defaults,
 * named real outputs, the names of its outcomes ("landed", "skipped_out",
 * ...) and a pure run function. A row's inputs are a dense vector of
 * nparams doubles in the table's order; a missing optional input is NaN.
 * Everything above this layer (designs, jobs, storage, analysis) works on
 * names and vectors, never on a particular model. A built-in model is
 * pure: no I/O, no mutable globals. Models described by manifests (a
 * plug-in library, a program) are added to the registry at start-up by
 * model/registry.h and flown through model/runner.h. */
#ifndef TS_MODEL_H
#define TS_MODEL_H

#include <stddef.h>

typedef enum {
    MODEL_REAL = 0,   /* a real number */
    MODEL_CHOICE = 1  /* one of choices[]; the value is the choice's index */
} model_param_kind;

typedef struct {
    const char *name;   /* "mass" */
    const char *unit;   /* "kg", "" for none */
    const char *help;   /* one line */
    model_param_kind kind;
    double def;         /* default; NaN = optional, absent unless given */
    const char *const *choices; /* MODEL_CHOICE only: NULL-terminated */
    double min, max;    /* bounds, checked by model_check when min < max
                         * (0, 0: unbounded, or check()'s own rules) */
} model_param;

typedef struct {
    const char *name;   /* "peak_accel" */
    const char *unit;
    const char *help;
} model_output;

struct model_source; /* model/registry.h: where a model from a manifest came from */

#define MODEL_FAILED (-1) /* status of a row that failed; its reason says why */

typedef struct model {
    const char *name;   /* "lifesat" */
    const char *help;
    size_t nparams;
    const model_param *params;
    size_t noutputs;
    const model_output *outputs;
    /* The values each output can take: out_range[2j] .. out_range[2j+1]
     * for output j when the first is below the second (a manifest's
     * "range"; equal: any finite value). NULL: no output declares one. */
    const double *out_range;
    size_t nstatuses;
    const char *const *statuses; /* statuses[0] is the normal outcome */

    /* Check a complete input vector; 0 or TS_EINVAL with a message naming
     * the input, its valid range and the value given. NULL: the bounds of
     * the inputs are all there is (model_check). */
    int (*check)(const double *in, char *err, size_t errlen);

    /* Fly one row: fill out[noutputs] and return a status index
     * (0 = normal), or MODEL_FAILED (any negative value) for a row the
     * model could not fly. A row that does not complete normally (e.g.
     * skips out) still fills what it can; outputs it cannot give are NaN.
     * Inputs must have passed check(). NULL for a model flown by an
     * external program (model/runner.h). */
    int (*run)(const double *in, double *out);

    /* Fly n rows (in: n x nparams, out: n x noutputs, status: n). Results
     * are bit-identical to n calls of run(). NULL: model_run_batch loops. */
    void (*run_batch)(size_t n, const double *in, double *out, int *status);

    /* NULL for a built-in model; for one read from a manifest, the file,
     * its protocol and settings, and its digest (model/registry.h). */
    const struct model_source *src;
} model_t;

/* The registry: the built-in models, plus those model_registry_load
 * (model/registry.h) found on the model path. model_find returns NULL for
 * an unknown name. */
const model_t *model_find(const char *name);
const model_t *model_default(void);          /* lifesat */
size_t model_count(void);
const model_t *model_at(size_t i);

/* Index of an input or output by name, or -1. */
int model_param_index(const model_t *m, const char *name);
int model_output_index(const model_t *m, const char *name);
int model_status_index(const model_t *m, const char *name);
/* Is name one of the statuses tsimoa itself stores for a row that failed
 * ("failed", "error", "invalid_input", "invalid_output", "lost")? No
 * model may name an outcome so (manifests are refused), so such a row
 * has no result, whatever its model; any other status is a model's
 * outcome, a row with a result. */
int model_status_is_failure(const char *name);

/* Fill in[nparams] with the defaults. */
void model_defaults(const model_t *m, double *in);

/* Parse a value for input p from text (a number, or a choice's name) into
 * *v; TS_EINVAL with a message if it is malformed or non-finite. Range
 * checks are check()'s job. */
int model_parse_value(const model_t *m, int p, const char *text, double *v,
                      char *err, size_t errlen);

/* Check a complete input vector: each input within its bounds (when it
 * has them; a model from a manifest takes finite numbers only), then
 * check() when the model has one. 0 or TS_EINVAL with a message naming
 * the input, its range and the value. */
int model_check(const model_t *m, const double *in, char *err, size_t errlen);

/* The model's own check() alone (a plug-in's; TS_OK when it has none):
 * TS_OK, or TS_EINVAL with check()'s message in err, or "model NAME's
 * check refused WHAT (it gave no message)" when it wrote none - a
 * plug-in's check may return any non-zero value and say nothing. */
int model_own_check(const model_t *m, const double *in, const char *what, char *err,
                    size_t errlen);

/* model_check of n rows in[n x nparams] at once: bad[i] = 1 for a row
 * model_check refuses, else 0; returns the rows that pass. The same
 * verdicts, found faster when the model's inputs declare no bounds (the
 * per-input loop then has nothing to refuse and only check() runs); ask
 * model_check for a refused row's message. */
size_t model_check_rows(const model_t *m, size_t n, const double *in, unsigned char *bad);

/* Can output j of a row the model says flew normally be v? 0 if so; 1 if
 * v is NaN or infinite, or outside the output's declared range, with why
 * (may be NULL) naming the output, the value and the range. */
int model_output_invalid(const model_t *m, size_t j, double v, char *why, size_t len);

/* The status of a row the model says flew normally with an output it
 * cannot produce (model_outputs_invalid). */
#define MODEL_INVALID_OUTPUT "invalid_output"

/* The verdict on the outputs out[m->noutputs] of one row the model says
 * flew normally, as a study records it: 0 if every one is possible; 1 if
 * not (the row is failed as MODEL_INVALID_OUTPUT), with why (may be NULL)
 * naming the output, as model_output_invalid does. The first infinite
 * output is named before any other fault: a result cannot carry an
 * infinity (PROTOCOL.md), so a worker judges those before it sends the
 * row (infinite_only 1) and the broker the rest (NaN, out of range).
 * infinite_only 0: the whole verdict, for a row flown in this process. */
int model_outputs_invalid(const model_t *m, const double *out, int infinite_only, char *why,
                          size_t len);

/* Fly n rows in this process through run_batch, or run() in a loop. A
 * model without run() (flown by an external program: model/runner.h)
 * gets every row MODEL_FAILED. */
void model_run_batch(const model_t *m, size_t n, const double *in,
                     double *out, int *status);

/* A comma-separated list of the model's input names, for messages. */
void model_param_names(const model_t *m, char *buf, size_t len);

#endif
