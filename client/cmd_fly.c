/* cmd_fly.c - `tsimoa fly`: fly one row of a model locally and print its
 * outputs, as an aligned table or one JSON object.
 *
 *   tsimoa fly [--model NAME] [--set NAME=VALUE ...] [--integrator paper|rk4]
 *              [--dt S] [--json]
 *
 * Everything goes through model.h by names; the only lifesat knowledge
 * here is which inputs form the spherical and the Cartesian initial state,
 * so that giving both is refused (the model cannot tell a default from a
 * value the user set). */
#include "client/cli_args.h"
#include "client/commands.h"

#include "base/err.h"
#include "model/model.h"
#include "model/runner.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_SETS 256

static const char *const s_spherical[] = { "longitude", "latitude", "altitude", "velocity",
                                           "flight_path", "azimuth", NULL };
static const char *const s_cartesian[] = { "pos_x", "pos_y", "pos_z",
                                           "vel_x", "vel_y", "vel_z", NULL };

static int s_in_list(const char *const *list, const char *name)
{
    for (size_t i = 0; list[i]; i++)
        if (strcmp(list[i], name) == 0)
            return 1;
    return 0;
}

static void s_format_default(const model_param *p, char *buf, size_t len)
{
    if (p->kind == MODEL_CHOICE)
        snprintf(buf, len, "%s", p->choices[(int)p->def]);
    else if (isnan(p->def))
        snprintf(buf, len, "(unset)");
    else
        snprintf(buf, len, "%.10g", p->def);
}

static void s_help(const model_t *m)
{
    printf("usage: tsimoa fly [--model NAME] [--set NAME=VALUE ...] [--integrator paper|rk4]\n"
           "                  [--dt S] [--json]\n"
           "\n"
           "Fly one row of a model locally and print its outputs. The defaults are\n"
           "the report's nominal flight (Table 3.6). A flight that skips out or times\n"
           "out is reported with its status (exit 0); a flight the model fails, or one\n"
           "with an output it cannot produce (" MODEL_INVALID_OUTPUT "), exits 1; bad input\n"
           "exits 2.\n"
           "\n"
           "options:\n"
           "  --model NAME        the model (default %s; models:", model_default()->name);
    for (size_t i = 0; i < model_count(); i++)
        printf(" %s", model_at(i)->name);
    printf(")\n"
           "  --set NAME=VALUE    set an input (repeatable)\n"
           "  --integrator NAME   same as --set integrator=NAME\n"
           "  --dt S              same as --set dt=S\n"
           "  --json              one JSON object: every output, \"status\", \"inputs\"\n"
           "\n"
           "inputs of %s (%s):\n", m->name, m->help);
    for (size_t i = 0; i < m->nparams; i++) {
        const model_param *p = &m->params[i];
        char def[64];
        s_format_default(p, def, sizeof def);
        printf("  %-14s %-7s %-12s %s", p->name, p->unit[0] ? p->unit : "-", def, p->help);
        if (p->kind == MODEL_CHOICE) {
            printf(" (");
            for (size_t c = 0; p->choices[c]; c++)
                printf("%s%s", c ? ", " : "", p->choices[c]);
            printf(")");
        }
        printf("\n");
    }
    if (model_param_index(m, "pos_x") >= 0)
        printf("\nGive the initial state either spherically (longitude .. azimuth) or as\n"
               "all six of pos_x .. vel_z, not both.\n");
    printf("\noutputs:\n");
    for (size_t i = 0; i < m->noutputs; i++)
        printf("  %-22s %-6s %s\n", m->outputs[i].name,
               m->outputs[i].unit[0] ? m->outputs[i].unit : "-", m->outputs[i].help);
    printf("\nstatuses:");
    for (size_t i = 0; i < m->nstatuses; i++)
        printf(" %s", m->statuses[i]);
    printf("\n");
}

static int s_usage_error(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static int s_usage_error(const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "tsimoa fly: ");
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fprintf(stderr, "\n");
    return TS_EXIT_USAGE;
}

/* Apply NAME=VALUE to in[]; remembers which inputs were set. */
static int s_apply(const model_t *m, const char *arg, double *in, char *set)
{
    char name[128], err[TS_ERRLEN];
    const char *eq = strchr(arg, '=');
    int p;

    if (!eq || eq == arg || (size_t)(eq - arg) >= sizeof name)
        return s_usage_error("--set takes NAME=VALUE (got '%s')", arg);
    memcpy(name, arg, (size_t)(eq - arg));
    name[eq - arg] = '\0';
    p = model_param_index(m, name);
    if (p < 0) {
        char names[2048];
        model_param_names(m, names, sizeof names);
        fprintf(stderr, "tsimoa fly: unknown input '%s' for model %s; valid names: %s\n",
                name, m->name, names);
        return TS_EXIT_USAGE;
    }
    /* ' 1560' is refused as a study id ' 1' is (strtod would skip the space) */
    if (m->params[p].kind != MODEL_CHOICE && cli_spaced(eq + 1))
        return s_usage_error("%s takes a number%s%s (got '%s')", name,
                             m->params[p].unit[0] ? " in " : "", m->params[p].unit, eq + 1);
    if (model_parse_value(m, p, eq + 1, &in[p], err, sizeof err) != TS_OK)
        return s_usage_error("%s", err);
    set[p] = 1;
    return TS_EXIT_OK;
}

/* lifesat's initial state: spherical or all six Cartesian, not both. */
static int s_check_state(const model_t *m, const char *set)
{
    int ncart = 0, nsph = 0;
    const char *sph = NULL;

    for (size_t i = 0; i < m->nparams; i++) {
        if (!set[i])
            continue;
        if (s_in_list(s_cartesian, m->params[i].name))
            ncart++;
        else if (s_in_list(s_spherical, m->params[i].name)) {
            nsph++;
            sph = m->params[i].name;
        }
    }
    if (ncart > 0 && nsph > 0) {
        fprintf(stderr, "tsimoa fly: give the initial state either spherically (longitude, "
                        "latitude, altitude, velocity, flight_path, azimuth) or as Cartesian "
                        "pos_x, pos_y, pos_z, vel_x, vel_y, vel_z, not both (%s was set "
                        "with Cartesian components)\n", sph);
        return TS_EXIT_USAGE;
    }
    if (ncart > 0 && ncart < 6) {
        fprintf(stderr, "tsimoa fly: a Cartesian initial state needs all six of pos_x, pos_y, "
                        "pos_z, vel_x, vel_y, vel_z (got %d of them)\n", ncart);
        return TS_EXIT_USAGE;
    }
    return TS_EXIT_OK;
}

static cJSON *s_number_or_null(double x)
{
    return isfinite(x) ? cJSON_CreateNumber(x) : cJSON_CreateNull();
}

static int s_print_json(const model_t *m, const double *in, const double *out, int status)
{
    cJSON *o = cJSON_CreateObject(), *ins = cJSON_CreateObject();
    char *text;

    if (!o || !ins) {
        cJSON_Delete(o);
        cJSON_Delete(ins);
        fprintf(stderr, "tsimoa fly: out of memory\n");
        return TS_EXIT_FAIL;
    }
    cJSON_AddStringToObject(o, "model", m->name);
    cJSON_AddStringToObject(o, "status", m->statuses[status]);
    for (size_t i = 0; i < m->noutputs; i++)
        cJSON_AddItemToObject(o, m->outputs[i].name, s_number_or_null(out[i]));
    for (size_t i = 0; i < m->nparams; i++) {
        const model_param *p = &m->params[i];
        if (p->kind == MODEL_CHOICE)
            cJSON_AddStringToObject(ins, p->name, p->choices[(int)in[i]]);
        else
            cJSON_AddItemToObject(ins, p->name, s_number_or_null(in[i]));
    }
    cJSON_AddItemToObject(o, "inputs", ins);
    text = cJSON_PrintUnformatted(o);
    cJSON_Delete(o);
    if (!text) {
        fprintf(stderr, "tsimoa fly: out of memory\n");
        return TS_EXIT_FAIL;
    }
    printf("%s\n", text);
    free(text);
    return TS_EXIT_OK;
}

static void s_print_table(const model_t *m, const double *in, const double *out, int status)
{
    int ip = model_param_index(m, "integrator"), id = model_param_index(m, "dt");

    printf("%s: %s", m->name, m->statuses[status]);
    if (ip >= 0 && id >= 0)
        printf(" (%s integrator, dt %g s)", m->params[ip].choices[(int)in[ip]], in[id]);
    printf("\n");
    for (size_t i = 0; i < m->noutputs; i++) {
        /* no value (NaN), or an infinity a row that did not fly normally
         * may give: a study stores neither (the JSON prints null) */
        if (!isfinite(out[i]))
            printf("  %-22s %14s\n", m->outputs[i].name, "-");
        else
            printf("  %-22s %14.6f%s%s\n", m->outputs[i].name, out[i],
                   m->outputs[i].unit[0] ? " " : "", m->outputs[i].unit);
    }
}

int cmd_fly(int argc, char **argv, const cli_global *g)
{
    const model_t *m = model_default();
    const char *sets[MAX_SETS];
    int nsets = 0, json = g ? g->json : 0, help = 0, rc, status;
    double *in = NULL, *out = NULL;
    char *set = NULL, err[TS_ERRLEN];
    char buf[MAX_SETS][160];
    int nbuf = 0;

    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *val = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            help = 1;
        } else if (strcmp(a, "--json") == 0) {
            json = 1;
        } else if (strcmp(a, "--model") == 0 || strcmp(a, "--set") == 0 ||
                   strcmp(a, "--integrator") == 0 || strcmp(a, "--dt") == 0) {
            if (!val)
                return s_usage_error("%s needs a value (see 'tsimoa fly --help')", a);
            i++;
            if (strcmp(a, "--model") == 0) {
                m = model_find(val);
                if (!m) {
                    fprintf(stderr, "tsimoa fly: unknown model '%s'; models:", val);
                    for (size_t k = 0; k < model_count(); k++)
                        fprintf(stderr, " %s", model_at(k)->name);
                    fprintf(stderr, " (a plug-in model's NAME.json is found on the model path: "
                                    "--model-path DIR or $TSIMOA_MODEL_PATH, docs/MODELS.md)\n");
                    return TS_EXIT_USAGE;
                }
            } else if (nsets >= MAX_SETS) {
                return s_usage_error("too many --set options (at most %d)", MAX_SETS);
            } else if (strcmp(a, "--set") == 0) {
                sets[nsets++] = val;
            } else {
                if (nbuf >= MAX_SETS || strlen(val) > 140)
                    return s_usage_error("%s: value too long or too many options ('%s')", a, val);
                snprintf(buf[nbuf], sizeof buf[nbuf], "%s=%s",
                         strcmp(a, "--dt") == 0 ? "dt" : "integrator", val);
                sets[nsets++] = buf[nbuf++];
            }
        } else if (strncmp(a, "--set=", 6) == 0) {
            if (nsets >= MAX_SETS)
                return s_usage_error("too many --set options (at most %d)", MAX_SETS);
            sets[nsets++] = a + 6;
        } else {
            return s_usage_error("unknown argument '%s' (see 'tsimoa fly --help')", a);
        }
    }
    if (help) {
        s_help(m);
        return TS_EXIT_OK;
    }

    in = calloc(m->nparams, sizeof *in);
    out = calloc(m->noutputs, sizeof *out);
    set = calloc(m->nparams, 1);
    rc = TS_EXIT_FAIL;
    if (!in || !out || !set) {
        fprintf(stderr, "tsimoa fly: out of memory\n");
        goto done;
    }
    model_defaults(m, in);
    for (int i = 0; i < nsets; i++)
        if ((rc = s_apply(m, sets[i], in, set)) != TS_EXIT_OK)
            goto done;
    if ((rc = s_check_state(m, set)) != TS_EXIT_OK)
        goto done;
    if (model_check(m, in, err, sizeof err) != TS_OK) {
        fprintf(stderr, "tsimoa fly: %s\n", err);
        rc = TS_EXIT_USAGE;
        goto done;
    }
    {
        /* through the model's protocol, as a worker flies it (a program
         * from the model path is started for this one row) */
        char reason[MODEL_REASON_MAX];
        model_runner *r = model_runner_new(m);
        if (!r) {
            fprintf(stderr, "tsimoa fly: out of memory\n");
            goto done;
        }
        model_runner_fly(r, 1, in, out, &status, reason, NULL);
        model_runner_free(r);
        if (status == MODEL_FAILED) {
            fprintf(stderr, "tsimoa fly: model %s failed: %s\n", m->name, reason);
            rc = TS_EXIT_FAIL;
            goto done;
        }
        /* the verdict a study would record: a normal flight with an output
         * the model cannot produce (infinite, NaN, outside its range) */
        if (status == 0 && model_outputs_invalid(m, out, 0, reason, sizeof reason)) {
            fprintf(stderr, "tsimoa fly: model %s failed (" MODEL_INVALID_OUTPUT "): %s\n",
                    m->name, reason);
            rc = TS_EXIT_FAIL;
            goto done;
        }
    }
    if (json) {
        rc = s_print_json(m, in, out, status);
    } else {
        s_print_table(m, in, out, status);
        rc = TS_EXIT_OK;
    }
done:
    free(in);
    free(out);
    free(set);
    return rc;
}
