/* run_dakota.c - protocol "dakota": a program run once per row on Dakota's
 * parameters and results files, as Dakota's fork interface runs an
 * analysis driver.
 *
 *     "run": {"protocol": "dakota", "command": ["./driver.sh"],
 *             "workdir": "/scratch/runs", "concurrency": 4,
 *             "timeout_ms": 600000}
 *
 * Per row, in a fresh work directory WORKDIR/NAME.EVAL.XXXXXX, the worker
 * writes params.in (model/dakota_io.h: the inputs as Dakota's variables
 * with their names as descriptors, the outputs as its functions, all
 * requested) and runs
 *
 *     command... params.in results.out
 *
 * there (command[0] resolved against the manifest's directory, no shell),
 * stdin from /dev/null, stdout and stderr into driver.log, and then reads
 * results.out. A row whose driver exits non-zero, is killed, runs past
 * timeout_ms, writes no results file, reports FAIL or writes something
 * that is not its outputs fails alone, with the reason and the kept work
 * directory; the directory of a row that succeeds is removed (kept too
 * with "keep_workdirs": true). Up to "concurrency" drivers run at once;
 * the runner never needs a restart, every row is settled by fly().
 *
 * Other settings: "parameters_format" ("standard" or "aprepro"),
 * "digits" (17, which reads back exactly, or 16 as Dakota writes),
 * "labeled" (results must carry the output names, as Dakota's "labeled"),
 * "analysis_components" (strings passed in the parameters file). The
 * driver's environment has TSIMOA_MODEL_DIR, the manifest's directory,
 * for the templates and files it needs. */
#include "model/runner.h"

#include "base/err.h"
#include "model/command.h"
#include "model/dakota_io.h"

#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <ftw.h>
#include <limits.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/pidfd.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#define DEFAULT_TIMEOUT_MS 600000L
#define MAX_CONCURRENCY 256
#define MAX_COMPONENTS 64
#define PARAMS_FILE "params.in"
#define RESULTS_FILE "results.out"
#define LOG_FILE "driver.log"

typedef struct {
    model_command cmd;
    char *workdir;       /* as given, or NULL: $TMPDIR or /tmp */
    long concurrency, timeout_ms, digits;
    int format, labeled, keep;
    char **comps;
    size_t ncomps;
} s_conf;

typedef struct {
    pid_t pid;           /* 0: slot free */
    int pidfd;           /* -1 when pidfd_open is not available */
    size_t row;
    int64_t deadline;
    int timed_out;
    char dir[PATH_MAX];
} s_job;

typedef struct {
    const model_t *m;
    const s_conf *c;
    char base[PATH_MAX];         /* where work directories go */
    const char **vnames, **fnames;
    char **argv;                 /* command, params.in, results.out */
    unsigned long long seq;      /* the last eval_id */
    s_job *jobs;
} s_state;

static const char *const s_fields[] = { "protocol", "command", "workdir", "concurrency",
                                        "timeout_ms", "parameters_format", "digits", "labeled",
                                        "analysis_components", "keep_workdirs" };

static void s_free_conf(void *conf)
{
    s_conf *c = conf;
    if (!c)
        return;
    model_command_free(&c->cmd);
    free(c->workdir);
    for (size_t i = 0; i < c->ncomps; i++)
        free(c->comps[i]);
    free(c->comps);
    free(c);
}


/* Would results.out's reader take the word s for a value or a failure,
 * not a label? A digit first, a whole number (nan, inf too), "fail". */
static int s_not_a_label(const char *s)
{
    char *end;
    if (isdigit((unsigned char)s[0]) || strcasecmp(s, "fail") == 0)
        return 1;
    strtod(s, &end);
    return end != s && *end == '\0';
}

static int s_parse(const cJSON *run, model_t *m, model_source *src, char *err, size_t errlen)
{
    s_conf *c = calloc(1, sizeof *c);
    const cJSON *v;
    int rc;
    if (!c)
        return TS_ENOMEM;
    src->conf = c;
    for (const cJSON *f = run->child; f; f = f->next) {
        size_t k = 0;
        while (k < sizeof s_fields / sizeof s_fields[0] && strcmp(f->string, s_fields[k]) != 0)
            k++;
        if (k == sizeof s_fields / sizeof s_fields[0] && strcmp(f->string, "numbered") == 0)
            return ts_err(err, errlen, TS_EINVAL,
                          "run.numbered is a setting of protocol lines only (dakota answers each "
                          "row in its own results file, nothing to number): remove it");
        if (k == sizeof s_fields / sizeof s_fields[0])
            return ts_err(err, errlen, TS_EINVAL,
                          "run: unknown field '%s' for protocol dakota (known: protocol, command, "
                          "workdir, concurrency, timeout_ms, parameters_format, digits, labeled, "
                          "analysis_components, keep_workdirs)", f->string);
    }
    if ((rc = model_run_int(run, "concurrency", 1, MAX_CONCURRENCY, 1, &c->concurrency, err,
                            errlen)) ||
        (rc = model_run_int(run, "timeout_ms", 1, 7L * 24 * 3600 * 1000, DEFAULT_TIMEOUT_MS,
                            &c->timeout_ms, err, errlen)) ||
        (rc = model_run_int(run, "digits", 16, 17, 17, &c->digits, err, errlen)) ||
        (rc = model_run_bool(run, "labeled", &c->labeled, err, errlen)) ||
        (rc = model_run_bool(run, "keep_workdirs", &c->keep, err, errlen)))
        return rc;
    c->format = DAKOTA_STANDARD;
    if ((v = cJSON_GetObjectItemCaseSensitive(run, "parameters_format"))) {
        if (cJSON_IsString(v) && strcmp(v->valuestring, "standard") == 0)
            c->format = DAKOTA_STANDARD;
        else if (cJSON_IsString(v) && strcmp(v->valuestring, "aprepro") == 0)
            c->format = DAKOTA_APREPRO;
        else
            return ts_err(err, errlen, TS_EINVAL,
                          "run.parameters_format takes \"standard\" or \"aprepro\"");
    }
    if ((v = cJSON_GetObjectItemCaseSensitive(run, "workdir"))) {
        char buf[PATH_MAX];
        if (!cJSON_IsString(v) || !v->valuestring[0])
            return ts_err(err, errlen, TS_EINVAL,
                          "run.workdir takes a directory name (relative to the manifest's "
                          "directory, or absolute)");
        if (model_source_resolve(src, v->valuestring, buf, sizeof buf - 64) != TS_OK)
            return ts_err(err, errlen, TS_EINVAL, "run.workdir: path too long");
        if (!(c->workdir = strdup(buf)))
            return TS_ENOMEM;
    }
    if ((v = cJSON_GetObjectItemCaseSensitive(run, "analysis_components"))) {
        size_t n = cJSON_IsArray(v) ? (size_t)cJSON_GetArraySize(v) : 0;
        if (!cJSON_IsArray(v) || n > MAX_COMPONENTS)
            return ts_err(err, errlen, TS_EINVAL,
                          "run.analysis_components takes an array of at most %d strings",
                          MAX_COMPONENTS);
        if (n && !(c->comps = calloc(n, sizeof *c->comps)))
            return TS_ENOMEM;
        for (const cJSON *e = v->child; e; e = e->next) {
            if (!cJSON_IsString(e) || !e->valuestring[0] || strpbrk(e->valuestring, "\n\r"))
                return ts_err(err, errlen, TS_EINVAL,
                              "run.analysis_components[%zu] must be a non-empty one-line string",
                              c->ncomps);
            if (!(c->comps[c->ncomps] = strdup(e->valuestring)))
                return TS_ENOMEM;
            c->ncomps++;
        }
    }
    for (size_t i = 0; i < m->nparams + m->noutputs; i++) {
        const char *name = i < m->nparams ? m->params[i].name : m->outputs[i - m->nparams].name;
        if (!name || !name[0] || strpbrk(name, " \t\r\n\v\f"))
            return ts_err(err, errlen, TS_EINVAL,
                          "%s '%s' cannot be a Dakota descriptor: use a name without blanks",
                          i < m->nparams ? "input" : "output", name ? name : "");
        /* results.out's reader takes a word that starts like a number (or
         * reads as one: nan, inf) for a value, and "fail" for a failed
         * evaluation: an output of such a name could not be its label */
        if (i >= m->nparams && s_not_a_label(name))
            return ts_err(err, errlen, TS_EINVAL,
                          "output '%s' cannot be a label in results.out: a word there that "
                          "starts with a digit or reads as a number (nan, inf) is a value, "
                          "and 'fail' a failed evaluation: rename the output (e.g. y_%s)",
                          name, name);
    }
    return model_command_parse(run, src, &c->cmd, err, errlen);
}

static int64_t s_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

static void s_close(void *state)
{
    s_state *s = state;
    if (!s)
        return;
    for (long i = 0; s->jobs && i < s->c->concurrency; i++) {
        s_job *j = &s->jobs[i];
        if (j->pid > 0) {
            kill(-j->pid, SIGKILL);
            kill(j->pid, SIGKILL);
            waitpid(j->pid, NULL, 0);
        }
        if (j->pidfd >= 0)
            close(j->pidfd);
    }
    free(s->jobs);
    free(s->vnames);
    free(s->fnames);
    free(s->argv);
    free(s);
}

static int s_open(const model_t *m, void **state, char *err, size_t errlen)
{
    const s_conf *c = m->src->conf;
    s_state *s = calloc(1, sizeof *s);
    struct stat st;
    if (!s)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory starting model %s", m->name);
    s->m = m;
    s->c = c;
    s->jobs = calloc((size_t)c->concurrency, sizeof *s->jobs);
    s->vnames = calloc(m->nparams + 1, sizeof *s->vnames);
    s->fnames = calloc(m->noutputs + 1, sizeof *s->fnames);
    s->argv = calloc(c->cmd.argc + 3, sizeof *s->argv);
    if (!s->jobs || !s->vnames || !s->fnames || !s->argv) {
        s_close(s);
        return ts_err(err, errlen, TS_ENOMEM, "out of memory starting model %s", m->name);
    }
    for (long i = 0; i < c->concurrency; i++)
        s->jobs[i].pidfd = -1;
    for (size_t i = 0; i < m->nparams; i++)
        s->vnames[i] = m->params[i].name;
    for (size_t i = 0; i < m->noutputs; i++)
        s->fnames[i] = m->outputs[i].name;
    for (size_t i = 0; i < c->cmd.argc; i++)
        s->argv[i] = c->cmd.argv[i];
    s->argv[c->cmd.argc] = PARAMS_FILE;
    s->argv[c->cmd.argc + 1] = RESULTS_FILE;
    const char *tmp = getenv("TMPDIR");
    snprintf(s->base, sizeof s->base - 64, "%s",
             c->workdir ? c->workdir : tmp && tmp[0] == '/' ? tmp : "/tmp");
    if (stat(s->base, &st) != 0 && errno == ENOENT && mkdir(s->base, 0755) != 0 &&
        errno != EEXIST) {
        int e = errno;
        ts_err(err, errlen, TS_EIO, "model %s: cannot make its work directory %s: %s",
               m->name, s->base, strerror(e));
        s_close(s); /* after the message: s->base is in s */
        return TS_EIO;
    }
    if (stat(s->base, &st) != 0 || !S_ISDIR(st.st_mode) || access(s->base, W_OK | X_OK) != 0) {
        ts_err(err, errlen, TS_EIO,
               "model %s: %s is not a directory this worker can write (run.workdir)", m->name,
               s->base);
        s_close(s);
        return TS_EIO;
    }
    *state = s;
    return TS_OK;
}

static int s_rm(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
    (void)st;
    (void)flag;
    (void)ftw;
    return remove(path);
}

/* Append up to max bytes of src to buf (len bytes used of cap). */
static void s_append(char *buf, size_t *len, size_t cap, const char *src, size_t max)
{
    size_t l = strlen(src);
    if (l > max)
        l = max;
    if (l > cap - 1 - *len)
        l = cap - 1 - *len;
    memcpy(buf + *len, src, l);
    *len += l;
    buf[*len] = '\0';
}

/* The driver's last line of output (driver.log), cleaned, into buf. */
static void s_last_line(const char *dir, char *buf, size_t len)
{
    char path[PATH_MAX + 16], tail[512];
    buf[0] = '\0';
    snprintf(path, sizeof path, "%s/" LOG_FILE, dir);
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return;
    off_t end = lseek(fd, 0, SEEK_END);
    off_t from = end > (off_t)sizeof tail - 1 ? end - (off_t)sizeof tail + 1 : 0;
    ssize_t n = pread(fd, tail, sizeof tail - 1, from);
    close(fd);
    if (n <= 0)
        return;
    while (n > 0 && (tail[n - 1] == '\n' || tail[n - 1] == '\r' || tail[n - 1] == ' '))
        n--;
    tail[n] = '\0';
    char *p = strrchr(tail, '\n');
    p = p ? p + 1 : tail;
    size_t used = 0;
    s_append(buf, &used, len, p, SIZE_MAX);
    for (p = buf; *p; p++) /* UTF-8 is kept: the runner marks what is not */
        if ((unsigned char)*p < 0x20 || (unsigned char)*p == 0x7f)
            *p = '?';
}

/* A failed row: what, the driver's last words, and where its files are.
 * The directory survives the cut to MODEL_REASON_MAX; what and the words
 * are shortened. */
static void s_failed(s_state *s, const s_job *j, double *out, int *status, char *reason,
                     const char *what)
{
    const model_t *m = s->m;
    char last[120];
    const char *kept = " (work directory kept: ";
    for (size_t k = 0; k < m->noutputs; k++)
        out[j->row * m->noutputs + k] = NAN;
    status[j->row] = MODEL_FAILED;
    s_last_line(j->dir, last, sizeof last);
    char *r = reason + j->row * MODEL_REASON_MAX;
    size_t len = 0, tail = strlen(kept) + strlen(j->dir) + 1;
    size_t room = tail < MODEL_REASON_MAX - 40 ? MODEL_REASON_MAX - 1 - tail : 40;
    r[0] = '\0';
    s_append(r, &len, MODEL_REASON_MAX, what, room);
    if (last[0] && len + 16 < room) {
        s_append(r, &len, MODEL_REASON_MAX, "; it said: ", room - len);
        s_append(r, &len, MODEL_REASON_MAX, last, room - len);
    }
    s_append(r, &len, MODEL_REASON_MAX, kept, SIZE_MAX);
    s_append(r, &len, MODEL_REASON_MAX, j->dir, SIZE_MAX);
    s_append(r, &len, MODEL_REASON_MAX, ")", 1);
}

/* Start row i's driver in a job slot. TS_OK, or the row failed (reason
 * set) and the slot stays free. */
static int s_start(s_state *s, s_job *j, size_t i, const double *in, double *out, int *status,
                   char *reason)
{
    const model_t *m = s->m;
    const s_conf *c = s->c;
    char eval_id[32], path[PATH_MAX + 16], err[TS_ERRLEN];
    j->row = i;
    j->timed_out = 0;
    snprintf(eval_id, sizeof eval_id, "%llu", ++s->seq);
    int k = snprintf(j->dir, sizeof j->dir, "%s/%s.%s.XXXXXX", s->base, m->name, eval_id);
    if (k < 0 || (size_t)k >= sizeof j->dir || !mkdtemp(j->dir)) {
        char *r = reason + i * MODEL_REASON_MAX;
        size_t len = 0;
        for (size_t o = 0; o < m->noutputs; o++)
            out[i * m->noutputs + o] = NAN;
        status[i] = MODEL_FAILED;
        r[0] = '\0';
        s_append(r, &len, MODEL_REASON_MAX, "cannot make a work directory: ", SIZE_MAX);
        s_append(r, &len, MODEL_REASON_MAX, k < 0 || (size_t)k >= sizeof j->dir ?
                 "path too long" : strerror(errno), SIZE_MAX);
        s_append(r, &len, MODEL_REASON_MAX, " in ", SIZE_MAX);
        s_append(r, &len, MODEL_REASON_MAX, s->base, SIZE_MAX);
        return TS_EIO;
    }
    dakota_params p = { .format = c->format, .digits = (int)c->digits,
                        .nvars = m->nparams, .var_names = s->vnames, .vars = in + i * m->nparams,
                        .nfns = m->noutputs, .fn_names = s->fnames,
                        .ncomps = c->ncomps, .comps = (const char *const *)c->comps,
                        .driver = c->cmd.argv[0], .eval_id = eval_id };
    const char *slash = strrchr(c->cmd.argv[0], '/');
    if (slash && slash[1])
        p.driver = slash + 1;
    snprintf(path, sizeof path, "%s/" PARAMS_FILE, j->dir);
    if (dakota_params_write(path, &p, err, sizeof err) != TS_OK) {
        s_failed(s, j, out, status, reason, err);
        return TS_EIO;
    }
    snprintf(path, sizeof path, "%s/" LOG_FILE, j->dir);
    int logfd = open(path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (logfd < 0) {
        snprintf(err, sizeof err, "cannot create %s: %s", LOG_FILE, strerror(errno));
        s_failed(s, j, out, status, reason, err);
        return TS_EIO;
    }
    pid_t parent = getpid();
    pid_t pid = fork();
    if (pid < 0) {
        snprintf(err, sizeof err, "cannot start the driver: fork: %s", strerror(errno));
        close(logfd);
        s_failed(s, j, out, status, reason, err);
        return TS_EIO;
    }
    if (pid == 0) {
        /* the driver: its own process group (killed whole on timeout),
         * dies with the worker child, default signals, no inherited fds */
        sigset_t none;
        setpgid(0, 0);
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (getppid() != parent)
            _exit(126);
        for (int sig = 1; sig < NSIG; sig++)
            signal(sig, SIG_DFL);
        sigemptyset(&none);
        sigprocmask(SIG_SETMASK, &none, NULL);
        int nullfd = open("/dev/null", O_RDONLY);
        if (nullfd < 0 || dup2(nullfd, 0) < 0 || dup2(logfd, 1) < 0 || dup2(logfd, 2) < 0)
            _exit(126);
        close_range(3, ~0U, 0);
        if (chdir(j->dir) != 0) {
            fprintf(stderr, "tsimoa-worker: cannot enter %s: %s\n", j->dir, strerror(errno));
            _exit(126);
        }
        setenv("TSIMOA_MODEL_DIR", m->src->dir, 1);
        execv(c->cmd.exe, s->argv);
        model_command_exec_failed("tsimoa-worker", &c->cmd, errno);
        _exit(127);
    }
    close(logfd);
    setpgid(pid, pid); /* also here, so a timeout kill finds the group */
    j->pid = pid;
    j->pidfd = (int)pidfd_open(pid, 0);
    j->deadline = s_ms() + c->timeout_ms;
    return TS_OK;
}

/* The driver of job j has ended with wait status ws: settle its row. */
static void s_finish(s_state *s, s_job *j, int ws, double *out, int *status, char *reason)
{
    const model_t *m = s->m;
    const s_conf *c = s->c;
    const char *drv = c->cmd.argv[0];
    char what[TS_ERRLEN], path[PATH_MAX + 16];
    if (j->pidfd >= 0)
        close(j->pidfd);
    j->pidfd = -1;
    j->pid = 0;
    if (j->timed_out) {
        snprintf(what, sizeof what, "driver %s ran past timeout_ms (%ld ms): killed", drv,
                 c->timeout_ms);
    } else if (WIFSIGNALED(ws)) {
        snprintf(what, sizeof what, "driver %s was killed by signal %d (%s)", drv, WTERMSIG(ws),
                 strsignal(WTERMSIG(ws)));
    } else if (WIFEXITED(ws) && WEXITSTATUS(ws) != 0) {
        snprintf(what, sizeof what, "driver %s exited with status %d%s", drv, WEXITSTATUS(ws),
                 WEXITSTATUS(ws) == 127 ? " (could not run it)" : "");
    } else {
        snprintf(path, sizeof path, "%s/" RESULTS_FILE, j->dir);
        double *o = out + j->row * m->noutputs;
        int rc = dakota_results_read(path, RESULTS_FILE, m->noutputs, s->fnames, c->labeled, o,
                                     what, sizeof what);
        if (rc == TS_OK) {
            status[j->row] = 0;
            if (!c->keep)
                nftw(j->dir, s_rm, 16, FTW_DEPTH | FTW_PHYS);
            return;
        }
    }
    s_failed(s, j, out, status, reason, what);
}

static int s_fly(void *state, size_t n, const double *in, double *out, int *status,
                 char *reason, const model_tick *tick, size_t *done)
{
    s_state *s = state;
    const long conc = s->c->concurrency;
    size_t next = 0, settled = 0;
    int64_t last_tick = s_ms();
    struct pollfd pf[MAX_CONCURRENCY];
    *done = 0;
    while (settled < n) {
        for (long k = 0; k < conc && next < n; k++) {
            if (s->jobs[k].pid > 0)
                continue;
            if (s_start(s, &s->jobs[k], next, in, out, status, reason) != TS_OK)
                settled++;
            next++;
        }
        int64_t now = s_ms();
        int64_t wait = INT64_MAX;
        nfds_t np = 0;
        int nopidfd = 0;
        for (long k = 0; k < conc; k++) {
            if (s->jobs[k].pid <= 0)
                continue;
            if (s->jobs[k].deadline - now < wait)
                wait = s->jobs[k].deadline - now;
            if (s->jobs[k].pidfd >= 0) {
                pf[np].fd = s->jobs[k].pidfd;
                pf[np++].events = POLLIN;
            } else {
                nopidfd = 1;
            }
        }
        if (wait == INT64_MAX)
            continue; /* nothing running: start more, or all settled */
        if (tick && tick->fn && tick->every_ms > 0) {
            int64_t t = last_tick + tick->every_ms - now;
            if (t <= 0) {
                tick->fn(tick->arg);
                last_tick = now;
                t = tick->every_ms;
            }
            if (t < wait)
                wait = t;
        }
        if (nopidfd && wait > 5)
            wait = 5; /* no pidfd: look again soon */
        if (wait < 0)
            wait = 0;
        if (poll(np ? pf : NULL, np, (int)wait) < 0 && errno != EINTR)
            poll(NULL, 0, 5);
        now = s_ms();
        for (long k = 0; k < conc; k++) {
            s_job *j = &s->jobs[k];
            int ws = 0;
            if (j->pid <= 0)
                continue;
            /* ended? (not reaped yet, so its process group's number
             * cannot go to another process): what it left running in its
             * group - `cmd &` in a driver script - ends with its row */
            siginfo_t si;
            si.si_pid = 0;
            if (waitid(P_PID, (id_t)j->pid, &si, WEXITED | WNOHANG | WNOWAIT) == 0 &&
                si.si_pid == j->pid)
                kill(-j->pid, SIGKILL);
            pid_t r = waitpid(j->pid, &ws, WNOHANG);
            if (r == 0 && now >= j->deadline) {
                kill(-j->pid, SIGKILL);
                kill(j->pid, SIGKILL);
                r = waitpid(j->pid, &ws, 0);
                j->timed_out = 1;
            }
            if (r == j->pid || (r < 0 && errno == ECHILD)) {
                s_finish(s, j, ws, out, status, reason);
                settled++;
            }
        }
    }
    *done = n;
    return TS_OK;
}

const model_protocol model_protocol_dakota = {
    .name = "dakota",
    .parse = s_parse,
    .free_conf = s_free_conf,
    .open = s_open,
    .fly = s_fly,
    .close = s_close,
};
