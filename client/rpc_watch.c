/* rpc_watch.c - see rpc_watch.h. */
#include "client/rpc_watch.h"

#include "client/commands.h"
#include "client/rpc_json.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define POLL_MS 100
#define PLAIN_EVERY_S 1.0
#define BAR_WIDTH 24

static double s_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void s_duration(double s, char *buf, size_t len)
{
    if (!isfinite(s) || s < 0) {
        snprintf(buf, len, "?");
    } else if (s < 60) {
        snprintf(buf, len, "%.1f s", s);
    } else if (s < 3600) {
        snprintf(buf, len, "%d:%02d", (int)(s / 60), (int)fmod(s, 60));
    } else {
        snprintf(buf, len, "%d:%02d:%02d", (int)(s / 3600), (int)fmod(s / 60, 60),
                 (int)fmod(s, 60));
    }
}

void rpc_format_state(const proto_study *s, char *buf, size_t len)
{
    char el[32], eta[32];
    s_duration(s->elapsed, el, sizeof el);
    s_duration(s->eta, eta, sizeof eta);
    /* A parent study (optimize, explore, campaign, ...) has no rows of its
     * own: its rows are its children's, so it shows no row count, rate or
     * ETA of its own, only its state, elapsed time and child studies. */
    int parent = s->children > 0 && s->rows_total == 0 && s->rows_done == 0;
    int n;
    if (parent)
        n = snprintf(buf, len, "study %llu %s: %s, %s elapsed", (unsigned long long)s->id,
                     s->name, proto_state_name(s->state), el);
    else
        n = snprintf(buf, len,
                     "study %llu %s: %s %llu/%llu rows (%llu failed), %.0f rows/s, %s elapsed",
                     (unsigned long long)s->id, s->name, proto_state_name(s->state),
                     (unsigned long long)s->rows_done, (unsigned long long)s->rows_total,
                     (unsigned long long)s->rows_failed, s->rate, el);
    if (n > 0 && (size_t)n < len && s->state == PROTO_RUNNING && !parent)
        n += snprintf(buf + n, len - (size_t)n, ", ETA %s", eta);
    if (n > 0 && (size_t)n < len && s->children)
        n += snprintf(buf + n, len - (size_t)n, ", %llu child stud%s",
                      (unsigned long long)s->children, s->children == 1 ? "y" : "ies");
    if (n > 0 && (size_t)n < len && s->message[0])
        snprintf(buf + n, len - (size_t)n, " (%s)", s->message);
}

void rpc_format_bar(const proto_study *s, char *buf, size_t len)
{
    char eta[32], name[24];
    int ended = s->state == PROTO_DONE || s->state == PROTO_FAILED ||
                s->state == PROTO_CANCELLED_STATE;
    int parent = s->children > 0 && s->rows_total == 0 && s->rows_done == 0;
    double frac = s->rows_total ? (double)s->rows_done / (double)s->rows_total : (ended ? 1 : 0);
    if (frac > 1)
        frac = 1;
    int fill = (int)(frac * BAR_WIDTH + 0.5);
    char bar[BAR_WIDTH + 1];

    if (fill > BAR_WIDTH)
        fill = BAR_WIDTH;
    for (int i = 0; i < BAR_WIDTH; i++)
        bar[i] = i < fill ? '#' : '-';
    bar[BAR_WIDTH] = '\0';
    snprintf(name, sizeof name, "%.23s", s->name);
    if (parent) { /* its rows are its children's: no count, rate or ETA of its own */
        s_duration(s->elapsed, eta, sizeof eta);
        snprintf(buf, len, "%-4llu %-23s [%s] %llu child stud%s  %s, %s elapsed",
                 (unsigned long long)s->id, name, bar, (unsigned long long)s->children,
                 s->children == 1 ? "y" : "ies", proto_state_name(s->state), eta);
        return;
    }
    if (s->state == PROTO_RUNNING || s->state == PROTO_QUEUED)
        s_duration(s->eta, eta, sizeof eta);
    else
        snprintf(eta, sizeof eta, "%s", proto_state_name(s->state));
    snprintf(buf, len, "%-4llu %-23s [%s] %llu/%llu %3.0f%% %8.0f rows/s  %s%s",
             (unsigned long long)s->id, name, bar, (unsigned long long)s->rows_done,
             (unsigned long long)s->rows_total, frac * 100, s->rate,
             (s->state == PROTO_RUNNING || s->state == PROTO_QUEUED) ? "ETA " : "", eta);
}

static void s_bar(const proto_study *s)
{
    char line[256];
    rpc_format_bar(s, line, sizeof line);
    printf("\r%s \033[K", line);
    fflush(stdout);
}

int rpc_watch(rpc_t *r, uint64_t study, int json, proto_study *final)
{
    int tty = !json && isatty(STDOUT_FILENO);
    double last_line = -1e9;
    proto_study prev;
    int have_prev = 0;
    int rc;

    memset(&prev, 0, sizeof prev);
    for (;;) {
        proto_msg req, rep;
        proto_msg_init(&req, PROTO_STATUS);
        req.study = study;
        rc = rpc_request(r, &req, PROTO_STATE, &rep);
        proto_msg_clear(&req);
        if (rc != TS_EXIT_OK) {
            proto_msg_clear(&rep);
            if (tty && have_prev)
                printf("\n");
            return rc;
        }
        proto_study s = rep.info;
        proto_msg_clear(&rep);
        int ended = s.state == PROTO_DONE || s.state == PROTO_FAILED ||
                    s.state == PROTO_CANCELLED_STATE;
        int changed = !have_prev || s.state != prev.state || s.rows_done != prev.rows_done;
        double now = s_now();
        if (tty) {
            s_bar(&s);
            if (ended)
                printf("\n");
        } else if (json) {
            if (changed) {
                cJSON *o = rpc_json_study(&s);
                char *txt = o ? cJSON_PrintUnformatted(o) : NULL;
                if (txt)
                    puts(txt);
                free(txt);
                cJSON_Delete(o);
                fflush(stdout);
            }
        } else if (ended || (changed && now - last_line >= PLAIN_EVERY_S) ||
                   (have_prev && s.state != prev.state)) {
            char line[1024];
            rpc_format_state(&s, line, sizeof line);
            puts(line);
            fflush(stdout);
            last_line = now;
        }
        prev = s;
        have_prev = 1;
        if (ended) {
            if (final)
                *final = s;
            return s.state == PROTO_DONE ? TS_EXIT_OK : TS_EXIT_FAIL;
        }
        struct timespec ts = { 0, POLL_MS * 1000000L };
        nanosleep(&ts, NULL);
    }
}
