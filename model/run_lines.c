/* run_lines.c - protocol "lines": a program started once per worker
 * child and kept running, one row per line each way.
 *
 *     "run": {"protocol": "lines", "command": ["python3", "mine.py"],
 *             "timeout_ms": 30000}
 *
 * The program runs in the manifest's directory with its stdin and stdout
 * on pipes (stderr is the worker's). For a batch the worker writes one
 * line per row - the inputs in manifest order, separated by spaces, each
 * as its shortest round-trip decimal (base/dtoa.h: it reads back to the
 * same double, and costs a tenth of %.17g) - while it reads the
 * answers, one line per row in the same order: the outputs in manifest
 * order (a number, nan or inf), optionally followed by a status name from
 * the manifest's statuses; or "error TEXT", which fails that row with
 * TEXT as its reason. A line with the wrong number of fields, a word that
 * is not a number or a status the model does not have fails its row and
 * the program is restarted for the rest (a stray line - a banner, a debug
 * print - puts every answer after it out of step with its row). A program
 * that exits, writes a line longer than LINE_MAX_BYTES or says nothing for
 * timeout_ms while rows wait fails the row it was answering, is killed
 * and started again for the rest (model_runner_fly). Output that answers
 * no row (written before the batch) restarts it before the batch.
 *
 * With "numbered": true each row line starts with a tag and a space, and
 * each answer must start with its row's tag and a space: an answer with
 * another tag, or none (a stray number), fails its row and restarts the
 * program like any line that is not an answer, so that no row takes
 * another's answer. The tag is a counter of the rows this program was
 * given, 1 for its first: the runner does not know the study's row
 * numbers, and a restarted program counts from 1 again. */
#include "model/runner.h"

#include "base/dtoa.h"
#include "base/err.h"
#include "model/command.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#define LINE_MAX_BYTES (1 << 20)
#define DEFAULT_TIMEOUT_MS 30000
#define EXIT_GRACE_MS 10000

typedef struct {
    model_command cmd;
    long timeout_ms;
    int numbered;           /* rows and answers carry a tag */
} s_conf;

typedef struct {
    const model_t *m;
    const s_conf *c;
    pid_t pid;
    int to_fd, from_fd;     /* the program's stdin, stdout */
    char *wbuf;             /* the batch's input text */
    size_t wcap;
    char *rbuf;             /* answer bytes not yet a whole line */
    size_t rlen, rcap;
    unsigned long long tag; /* numbered: the next row's tag (from 1) */
} s_state;

static int s_parse(const cJSON *run, model_t *m, model_source *src, char *err, size_t errlen)
{
    (void)m;
    s_conf *c = calloc(1, sizeof *c);
    int rc;
    if (!c)
        return TS_ENOMEM;
    src->conf = c;
    for (const cJSON *f = run->child; f; f = f->next)
        if (strcmp(f->string, "protocol") != 0 && strcmp(f->string, "command") != 0 &&
            strcmp(f->string, "timeout_ms") != 0 && strcmp(f->string, "numbered") != 0)
            return ts_err(err, errlen, TS_EINVAL,
                          "run: unknown field '%s' for protocol lines (known: protocol, command, "
                          "timeout_ms, numbered)", f->string);
    if ((rc = model_run_int(run, "timeout_ms", 1, 24L * 3600 * 1000, DEFAULT_TIMEOUT_MS,
                            &c->timeout_ms, err, errlen)) ||
        (rc = model_run_bool(run, "numbered", &c->numbered, err, errlen)))
        return rc;
    return model_command_parse(run, src, &c->cmd, err, errlen);
}

static void s_free_conf(void *conf)
{
    s_conf *c = conf;
    if (!c)
        return;
    model_command_free(&c->cmd);
    free(c);
}

static int64_t s_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

/* Kill the program (its process group) and reap it; its exit as text
 * ("killed" when it had to be). grace_ms: how long a program that closed
 * its output may take to exit on its own before it is killed. Its process
 * group is killed even when it exited: a child it started in the
 * background ("cmd &") would live on, and could hold the pipes. The
 * leader is reaped only after that (waitid WNOWAIT), so that its pid,
 * the group's id, cannot have been given to another process. tick (or
 * NULL) is called every 250 ms of the grace: a worker's heartbeat. */
static void s_stop(s_state *s, char *how, size_t len, int grace_ms, const model_tick *tick)
{
    int st = 0;
    if (s->to_fd >= 0)
        close(s->to_fd);
    if (s->from_fd >= 0)
        close(s->from_fd);
    s->to_fd = s->from_fd = -1;
    if (how && len)
        how[0] = '\0';
    if (s->pid > 0) {
        int gone = 0;
        for (int waited = 0;; waited += 10) {
            siginfo_t si;
            si.si_pid = 0;
            if (waitid(P_PID, (id_t)s->pid, &si, WEXITED | WNOHANG | WNOWAIT) != 0) {
                s->pid = 0; /* not ours to reap (cannot happen): its id may be another's */
                return;
            }
            if (si.si_pid == s->pid) {
                gone = 1;
                break;
            }
            if (waited >= grace_ms)
                break;
            struct timespec ts = { 0, 10 * 1000000L };
            nanosleep(&ts, NULL);
            /* the grace can be seconds: the caller's heartbeat goes on */
            if (tick && tick->fn && waited % 250 == 240)
                tick->fn(tick->arg);
        }
        kill(-s->pid, SIGKILL);
        if (!gone)
            kill(s->pid, SIGKILL);
        pid_t r = waitpid(s->pid, &st, 0);
        if (how && !gone)
            snprintf(how, len, "killed");
        else if (how && r == s->pid) {
            if (WIFEXITED(st))
                snprintf(how, len, "exited with status %d", WEXITSTATUS(st));
            else if (WIFSIGNALED(st))
                snprintf(how, len, "was killed by signal %d (%s)", WTERMSIG(st),
                         strsignal(WTERMSIG(st)));
        }
        s->pid = 0;
    }
}

static void s_close(void *state)
{
    s_state *s = state;
    if (!s)
        return;
    s_stop(s, NULL, 0, 0, NULL);
    free(s->wbuf);
    free(s->rbuf);
    free(s);
}

static int s_open(const model_t *m, void **state, char *err, size_t errlen)
{
    const s_conf *c = m->src->conf;
    int in[2], out[2];
    s_state *s = calloc(1, sizeof *s);
    if (!s)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory starting model %s", m->name);
    dtoa_init(); /* its tables, before any thread of the caller formats */
    s->m = m;
    s->c = c;
    s->to_fd = s->from_fd = -1;
    s->tag = 1;
    if (pipe2(in, O_CLOEXEC) != 0) {
        free(s);
        return ts_err(err, errlen, TS_EIO, "cannot make a pipe for model %s: %s", m->name,
                      strerror(errno));
    }
    if (pipe2(out, O_CLOEXEC) != 0) {
        close(in[0]);
        close(in[1]);
        free(s);
        return ts_err(err, errlen, TS_EIO, "cannot make a pipe for model %s: %s", m->name,
                      strerror(errno));
    }
    pid_t pid = fork();
    if (pid < 0) {
        close(in[0]);
        close(in[1]);
        close(out[0]);
        close(out[1]);
        free(s);
        return ts_err(err, errlen, TS_EIO, "cannot start model %s: fork: %s", m->name,
                      strerror(errno));
    }
    if (pid == 0) {
        /* the program: its own process group (killed whole), dies with
         * the worker child, default signals, stdin/stdout on the pipes */
        sigset_t none;
        setpgid(0, 0);
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        for (int sig = 1; sig < NSIG; sig++)
            signal(sig, SIG_DFL);
        sigemptyset(&none);
        sigprocmask(SIG_SETMASK, &none, NULL);
        if (dup2(in[0], 0) < 0 || dup2(out[1], 1) < 0)
            _exit(126);
        if (chdir(m->src->dir) != 0) {
            fprintf(stderr, "tsimoa-worker: model %s: cannot enter %s: %s\n", m->name,
                    m->src->dir, strerror(errno));
            _exit(126);
        }
        execv(c->cmd.exe, c->cmd.argv);
        char who[128];
        snprintf(who, sizeof who, "tsimoa-worker: model %s", m->name);
        model_command_exec_failed(who, &c->cmd, errno);
        _exit(127);
    }
    close(in[0]);
    close(out[1]);
    s->pid = pid;
    s->to_fd = in[1];
    s->from_fd = out[0];
    fcntl(s->to_fd, F_SETFL, fcntl(s->to_fd, F_GETFL) | O_NONBLOCK);
    fcntl(s->from_fd, F_SETFL, fcntl(s->from_fd, F_GETFL) | O_NONBLOCK);
    *state = s;
    return TS_OK;
}

/* The batch's input text into s->wbuf (numbered: each line tagged from
 * s->tag on); its length. */
static size_t s_format(s_state *s, size_t n, const double *in)
{
    size_t np = s->m->nparams, need = n * np * 26 + n * (s->c->numbered ? 22 : 1) + DTOA_BUFSIZE, len = 0;
    if (need > s->wcap) {
        char *b = realloc(s->wbuf, need);
        if (!b)
            return 0;
        s->wbuf = b;
        s->wcap = need;
    }
    for (size_t i = 0; i < n; i++) {
        if (s->c->numbered)
            len += (size_t)snprintf(s->wbuf + len, need - len, "%llu ", s->tag + i);
        for (size_t j = 0; j < np; j++) {
            if (j)
                s->wbuf[len++] = ' ';
            len += dtoa_shortest(in[i * np + j], s->wbuf + len);
        }
        s->wbuf[len++] = '\n';
    }
    return len;
}

#define ROWFAIL(...) snprintf(reason, MODEL_REASON_MAX, __VA_ARGS__)
#define ROWFAIL_AT(i, ...) snprintf(reason + (i) * MODEL_REASON_MAX, MODEL_REASON_MAX, __VA_ARGS__)

/* Numbered: the answer line after its tag, which must be tag and a space
 * (or tab); NULL when it is not (a stray line, a number, another row's
 * tag), the row's reason quoting the line and what was expected. */
static char *s_untag(char *line, unsigned long long tag, char *reason)
{
    char want[24], *p = line;
    size_t l = strlen(line), wl;
    while (l && (line[l - 1] == '\r' || line[l - 1] == ' ' || line[l - 1] == '\t'))
        line[--l] = '\0';
    while (*p == ' ' || *p == '\t')
        p++;
    wl = (size_t)snprintf(want, sizeof want, "%llu", tag);
    if (strncmp(p, want, wl) == 0 && (p[wl] == ' ' || p[wl] == '\t'))
        return p + wl + 1;
    ROWFAIL("the program's answer '%.80s' does not start with this row's tag %s and a space "
            "(numbered: answer '%s ' then the outputs)", p, want, want);
    return NULL;
}

/* One answer line (NUL-terminated, no newline) for a row. Returns 0 for
 * an answer (outputs and a status, or "error TEXT"), 1 for a line that is
 * not one: the row fails with the line quoted in its reason. */
static int s_answer(const model_t *m, char *line, double *out, int *status, char *reason)
{
    size_t no = m->noutputs, k = 0;
    char *p = line, *save = NULL, *tok, *status_word = NULL;
    size_t l = strlen(line);
    while (l && (line[l - 1] == '\r' || line[l - 1] == ' ' || line[l - 1] == '\t'))
        line[--l] = '\0';
    while (*p == ' ' || *p == '\t')
        p++;
    for (size_t j = 0; j < no; j++)
        out[j] = NAN;
    *status = MODEL_FAILED;
    if (strncmp(p, "error", 5) == 0 && (p[5] == '\0' || p[5] == ' ' || p[5] == '\t')) {
        p += 5;
        while (*p == ' ' || *p == '\t')
            p++;
        ROWFAIL("%s", *p ? p : "the program answered 'error'");
        return 0;
    }
    char copy[96];
    snprintf(copy, sizeof copy, "%s", p);
    for (tok = strtok_r(p, " \t", &save); tok; tok = strtok_r(NULL, " \t", &save), k++) {
        if (k < no) {
            char *end;
            double v = strtod(tok, &end);
            if (end == tok || *end)
                break;
            out[k] = v;
        } else if (k == no) {
            status_word = tok;
        }
    }
    if (tok && k < no) {
        ROWFAIL("the program's answer '%.80s' has '%.32s' for output %s: answer %zu numbers "
                "(nan allowed), then optionally a status", copy, tok, m->outputs[k].name, no);
        size_t rl = strlen(reason); /* the usual cause, and its fix */
        snprintf(reason + rl, MODEL_REASON_MAX - rl, "; write a banner or debug print to "
                 "standard error");
    } else if (k < no || k > no + 1) {
        ROWFAIL("the program answered %zu field%s ('%.80s'), model %s has %zu output%s (then "
                "optionally a status)", k, k == 1 ? "" : "s", copy, m->name, no,
                no == 1 ? "" : "s");
    } else if (status_word && model_status_index(m, status_word) < 0) {
        ROWFAIL("the program's answer '%.80s' ends in '%.32s', not a status of model %s (its "
                "statuses: %s%s)", copy, status_word, m->name, m->statuses[0],
                m->nstatuses > 1 ? ", ..." : "");
    } else {
        *status = status_word ? model_status_index(m, status_word) : 0;
        return 0;
    }
    for (size_t j = 0; j < no; j++)
        out[j] = NAN;
    return 1;
}

static void s_too_long(const model_t *m, char *reason)
{
    ROWFAIL("model %s: the program wrote a line of more than %d bytes: killed and restarted",
            m->name, LINE_MAX_BYTES);
}

/* The reason of a row whose answer never ended: the program wrote the
 * s->rlen bytes in s->rbuf, and no newline, for timeout_ms. */
static void s_unended(const s_state *s, char *reason)
{
    char q[64];
    size_t n = s->rlen < sizeof q - 1 ? s->rlen : sizeof q - 1;
    for (size_t i = 0; i < n; i++) {
        unsigned char ch = (unsigned char)s->rbuf[i];
        q[i] = ch < 0x20 || ch == 0x7f ? '?' : (char)ch;
    }
    q[n] = '\0';
    ROWFAIL("model %s: the program wrote '%s%s' (%zu bytes) but no newline for %ld ms (its "
            "timeout_ms): end every answer with a newline and flush; killed and restarted",
            s->m->name, q, s->rlen > n ? "..." : "", s->rlen, s->c->timeout_ms);
}

static int s_fly(void *state, size_t n, const double *in, double *out, int *status,
                 char *reason, const model_tick *tick, size_t *done)
{
    s_state *s = state;
    const model_t *m = s->m;
    size_t no = m->noutputs, answered = 0, wlen, woff = 0;
    int64_t last = s_ms(), last_tick = last;
    char how[96], why[MODEL_REASON_MAX];
    *done = 0;
    if (n == 0)
        return TS_OK;
    {
        /* output before the batch answers no row: out of step */
        struct pollfd pf = { s->from_fd, POLLIN, 0 };
        if (poll(&pf, 1, 0) > 0 || s->rlen) {
            snprintf(reason, MODEL_REASON_MAX, "model %s: the program wrote output that answered "
                     "no row, or exited: restarted", m->name);
            return TS_EMODEL;
        }
    }
    if ((wlen = s_format(s, n, in)) == 0) {
        snprintf(reason, MODEL_REASON_MAX, "out of memory formatting the rows for model %s", m->name);
        *done = 1;
        status[0] = MODEL_FAILED;
        return TS_EMODEL;
    }
    /* the tags of this batch's rows are never given again to this program */
    unsigned long long base = s->tag;
    s->tag += n;
    while (answered < n) {
        struct pollfd pf[2] = { { s->from_fd, POLLIN, 0 }, { s->to_fd, POLLOUT, 0 } };
        int nf = woff < wlen && s->to_fd >= 0 ? 2 : 1;
        int64_t now = s_ms();
        long wait = (long)(last + s->c->timeout_ms - now);
        if (tick && tick->fn && tick->every_ms > 0) {
            long t = (long)(last_tick + tick->every_ms - now);
            if (t <= 0) {
                tick->fn(tick->arg);
                last_tick = now;
                t = tick->every_ms;
            }
            if (t < wait)
                wait = t;
        }
        if (wait < 0)
            wait = 0;
        int r = poll(pf, (nfds_t)nf, (int)wait);
        if (r < 0 && errno != EINTR) {
            snprintf(why, sizeof why, "model %s: poll: %s", m->name, strerror(errno));
            goto broken;
        }
        now = s_ms();
        if (r <= 0) {
            if (now - last >= s->c->timeout_ms) {
                s_stop(s, NULL, 0, 0, NULL);
                if (s->rlen) /* an answer without its newline (print, not write) */
                    s_unended(s, reason + answered * MODEL_REASON_MAX);
                else
                    snprintf(reason + answered * MODEL_REASON_MAX, MODEL_REASON_MAX,
                             "model %s: the program gave no answer for %ld ms (its timeout_ms): "
                             "killed and restarted", m->name, s->c->timeout_ms);
                goto fail_row;
            }
            continue;
        }
        if (nf == 2 && (pf[1].revents & (POLLOUT | POLLERR | POLLHUP))) {
            ssize_t w = write(s->to_fd, s->wbuf + woff, wlen - woff);
            if (w > 0) {
                woff += (size_t)w;
            } else if (w < 0 && errno != EAGAIN && errno != EINTR) {
                /* it closed its stdin: read what it still says, then EOF */
                close(s->to_fd);
                s->to_fd = -1;
            }
        }
        if (pf[0].revents & (POLLIN | POLLERR | POLLHUP)) {
            if (s->rcap - s->rlen < 65536) {
                size_t cap = s->rcap ? s->rcap * 2 : 131072;
                char *b = realloc(s->rbuf, cap + 1);
                if (!b) {
                    snprintf(why, sizeof why, "out of memory reading model %s's answers", m->name);
                    goto broken;
                }
                s->rbuf = b;
                s->rcap = cap;
            }
            ssize_t got = read(s->from_fd, s->rbuf + s->rlen, s->rcap - s->rlen);
            if (got == 0 || (got < 0 && errno != EAGAIN && errno != EINTR)) {
                /* it may take up to its timeout_ms to exit, not longer */
                int grace = s->c->timeout_ms < EXIT_GRACE_MS ? (int)s->c->timeout_ms
                                                             : EXIT_GRACE_MS;
                s_stop(s, how, sizeof how, grace, tick);
                if (strcmp(how, "killed") == 0)
                    snprintf(reason + answered * MODEL_REASON_MAX, MODEL_REASON_MAX,
                             "model %s: the program closed its output before answering this row "
                             "but did not exit within %d ms: killed and restarted (write the "
                             "answers to standard output and keep it open)", m->name, grace);
                else
                    snprintf(reason + answered * MODEL_REASON_MAX, MODEL_REASON_MAX,
                             "model %s: the program %s before answering this row%s: restarted",
                             m->name, how[0] ? how : "closed its output",
                             strcmp(how, "exited with status 127") == 0
                                 ? " (could not run it? the worker's log, its standard error, "
                                   "says why)" : "");
                goto fail_row;
            }
            if (got < 0)
                continue;
            last = now;
            s->rlen += (size_t)got;
            /* every whole line answers the next row */
            size_t start = 0;
            char *nl;
            while (answered < n &&
                   (nl = memchr(s->rbuf + start, '\n', s->rlen - start)) != NULL) {
                char *line = s->rbuf + start;
                *nl = '\0';
                if ((size_t)(nl - line) > LINE_MAX_BYTES) {
                    /* the limit holds however the line was read */
                    s_stop(s, NULL, 0, 0, NULL);
                    s_too_long(m, reason + answered * MODEL_REASON_MAX);
                    goto fail_row;
                }
                if (memchr(line, '\0', (size_t)(nl - line))) {
                    /* text after a NUL would be cut off unseen: not an answer */
                    ROWFAIL_AT(answered, "the program's answer holds a NUL byte (at byte %zu of "
                               "%zu): an answer is text, numbers then optionally a status",
                               strlen(line) + 1, (size_t)(nl - line));
                    line = NULL;
                } else if (s->c->numbered) {
                    line = s_untag(line, base + answered, reason + answered * MODEL_REASON_MAX);
                }
                if (!line || s_answer(m, line, out + answered * no, status + answered,
                                      reason + answered * MODEL_REASON_MAX)) {
                    /* a line that is not an answer (a banner, a debug
                     * print) would put the answers after it out of step
                     * with their rows (numbered: so would an answer with
                     * the wrong tag): the rest go to a fresh program */
                    char *r = reason + answered * MODEL_REASON_MAX;
                    size_t rl = strlen(r);
                    snprintf(r + rl, MODEL_REASON_MAX - rl, "; restarted");
                    s_stop(s, NULL, 0, 0, NULL);
                    goto fail_row;
                }
                answered++;
                start = (size_t)(nl - s->rbuf) + 1;
            }
            memmove(s->rbuf, s->rbuf + start, s->rlen - start);
            s->rlen -= start;
            if (s->rlen > LINE_MAX_BYTES) {
                s_stop(s, NULL, 0, 0, NULL);
                s_too_long(m, reason + answered * MODEL_REASON_MAX);
                goto fail_row;
            }
        }
    }
    *done = n;
    return TS_OK;

broken:
    s_stop(s, NULL, 0, 0, NULL);
    snprintf(reason + answered * MODEL_REASON_MAX, MODEL_REASON_MAX, "%s", why);
fail_row:
    s->rlen = 0;
    for (size_t j = 0; j < no; j++)
        out[answered * no + j] = NAN;
    status[answered] = MODEL_FAILED;
    *done = answered + 1;
    return TS_EMODEL;
}

const model_protocol model_protocol_lines = {
    .name = "lines",
    .parse = s_parse,
    .free_conf = s_free_conf,
    .open = s_open,
    .fly = s_fly,
    .close = s_close,
};
