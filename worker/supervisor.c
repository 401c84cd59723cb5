/* supervisor.c - see supervisor.h.
 *
 * The parent blocks SIGCHLD, SIGTERM, SIGINT and SIGHUP and takes them one
 * at a time with sigtimedwait, so no handler races with waitpid; the only
 * timer is the wait for a delayed restart or for the stop deadline. */
#include "worker/supervisor.h"

#include "base/err.h"
#include "worker/worker_log.h"

#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#define RESTART_RING 64 /* most restarts remembered per slot */

typedef struct {
    pid_t pid;              /* 0: not running */
    double due;             /* restart time when pid == 0 and not stopping */
    int nrestarts;          /* restarts remembered in ring (<= RESTART_RING) */
    int head;
    double ring[RESTART_RING]; /* times of recent (re)starts */
} s_slot;

static double s_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

#define s_log(o, level, ...) worker_log((o)->log_level, (level), __VA_ARGS__)

/* Fork the child for slot; returns its pid or -1. */
static pid_t s_spawn(const supervisor_opts *o, int slot, supervisor_child_fn fn, void *arg,
                     const sigset_t *oldmask)
{
    pid_t parent = getpid();
    fflush(NULL);
    pid_t pid = fork();
    if (pid < 0) {
        s_log(o, 0, "fork for child %d failed: %s", slot, strerror(errno));
        return -1;
    }
    if (pid == 0) {
        struct sigaction sa;
        memset(&sa, 0, sizeof sa);
        sa.sa_handler = SIG_DFL;
        sigaction(SIGTERM, &sa, NULL);
        sigaction(SIGINT, &sa, NULL);
        sigaction(SIGHUP, &sa, NULL);
        sigaction(SIGCHLD, &sa, NULL);
        prctl(PR_SET_PDEATHSIG, SIGTERM);
        if (getppid() != parent) /* the parent died before prctl */
            _exit(0);
        sigprocmask(SIG_SETMASK, oldmask, NULL);
        int rc = fn(slot, arg);
        fflush(NULL);
        _exit(rc);
    }
    return pid;
}

/* When may slot s start again? now, or when the oldest of restart_max
 * recent starts leaves the window. */
static double s_next_start(const supervisor_opts *o, const s_slot *s, double now)
{
    int max = o->restart_max < RESTART_RING ? o->restart_max : RESTART_RING;
    if (s->nrestarts < max)
        return now;
    /* the max-th most recent start */
    int idx = (s->head - max + RESTART_RING * 2) % RESTART_RING;
    double t = s->ring[idx] + o->restart_window_s;
    return t > now ? t : now;
}

static void s_note_start(s_slot *s, double now)
{
    s->ring[s->head] = now;
    s->head = (s->head + 1) % RESTART_RING;
    if (s->nrestarts < RESTART_RING)
        s->nrestarts++;
}

static void s_describe(int status, char *buf, size_t len)
{
    if (WIFEXITED(status))
        snprintf(buf, len, "exited with status %d", WEXITSTATUS(status));
    else if (WIFSIGNALED(status))
        snprintf(buf, len, "was killed by signal %d (%s)", WTERMSIG(status),
                 strsignal(WTERMSIG(status)));
    else
        snprintf(buf, len, "stopped (status %d)", status);
}

int supervisor_run(const supervisor_opts *o, supervisor_child_fn fn, void *arg,
                   char *err, size_t errlen)
{
    sigset_t set, oldmask;
    s_slot *slots;
    int n = o->children;
    int stopping = 0, killed = 0, running = 0, failures = 0, config_error = 0;
    int hurried = 0; /* a second stop signal came: kill now */
    double deadline = 0;

    if (n < 1)
        return ts_err(err, errlen, TS_EINVAL, "need at least one child (-n 1)");
    slots = calloc((size_t)n, sizeof *slots);
    if (!slots)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory for %d children", n);
    sigemptyset(&set);
    sigaddset(&set, SIGCHLD);
    sigaddset(&set, SIGTERM);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGHUP);
    if (sigprocmask(SIG_BLOCK, &set, &oldmask) != 0) {
        free(slots);
        return ts_err(err, errlen, TS_EIO, "sigprocmask: %s", strerror(errno));
    }
    double now = s_now();
    for (int i = 0; i < n; i++) {
        slots[i].due = now;
    }
    s_log(o, 2, "supervising %d worker%s", n, n == 1 ? "" : "s");

    for (;;) {
        now = s_now();
        /* start what is due */
        double wake = now + 3600;
        if (!stopping) {
            for (int i = 0; i < n; i++) {
                if (slots[i].pid)
                    continue;
                if (slots[i].due <= now) {
                    pid_t pid = s_spawn(o, i, fn, arg, &oldmask);
                    if (pid < 0) {
                        slots[i].due = now + 1.0;
                    } else {
                        slots[i].pid = pid;
                        s_note_start(&slots[i], now);
                        running++;
                        s_log(o, 3, "child %d started as pid %d", i, (int)pid);
                        continue;
                    }
                }
                if (slots[i].due < wake)
                    wake = slots[i].due;
            }
        } else {
            if (running == 0)
                break;
            if (!killed && now >= deadline) {
                if (!hurried) /* a second signal said so already */
                    s_log(o, 1, "children still running after %d s: killing them",
                          o->stop_timeout_s);
                for (int i = 0; i < n; i++)
                    if (slots[i].pid)
                        kill(slots[i].pid, SIGKILL);
                killed = 1;
            }
            wake = killed ? now + 1.0 : deadline;
        }

        double dt = wake - now;
        if (dt < 0.001)
            dt = 0.001;
        struct timespec ts = { (time_t)dt, (long)((dt - (double)(time_t)dt) * 1e9) };
        siginfo_t info;
        int sig = sigtimedwait(&set, &info, &ts);
        if (sig < 0) {
            if (errno == EAGAIN || errno == EINTR)
                continue;
            s_log(o, 0, "sigtimedwait: %s", strerror(errno));
            continue;
        }
        if (sig == SIGCHLD) {
            int status;
            pid_t pid;
            while ((pid = waitpid(-1, &status, WNOHANG)) > 0) {
                for (int i = 0; i < n; i++) {
                    if (slots[i].pid != pid)
                        continue;
                    char why[128];
                    slots[i].pid = 0;
                    running--;
                    s_describe(status, why, sizeof why);
                    if (stopping) {
                        s_log(o, 3, "child %d (pid %d) %s", i, (int)pid, why);
                        if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0))
                            failures++;
                        break;
                    }
                    if (WIFEXITED(status) && WEXITSTATUS(status) == SUPERVISOR_EXIT_CONFIG) {
                        /* the same configuration would fail the same way:
                         * no restart, stop the others, exit non-zero */
                        s_log(o, 0, "child %d (pid %d) cannot work with this configuration "
                                    "(its message above): stopping", i, (int)pid);
                        config_error = 1;
                        stopping = 1;
                        deadline = s_now() + o->stop_timeout_s;
                        for (int k = 0; k < n; k++)
                            if (slots[k].pid)
                                kill(slots[k].pid, SIGTERM);
                        break;
                    }
                    now = s_now();
                    slots[i].due = s_next_start(o, &slots[i], now);
                    if (slots[i].due > now)
                        s_log(o, 1, "child %d (pid %d) %s; %d restarts in %d s, next in %.1f s",
                              i, (int)pid, why, o->restart_max, o->restart_window_s,
                              slots[i].due - now);
                    else
                        s_log(o, 1, "child %d (pid %d) %s; restarting it", i, (int)pid, why);
                    break;
                }
            }
        } else if (!stopping) {
            s_log(o, 2, "%s: stopping %d worker%s (they finish their current job)",
                  strsignal(sig), running, running == 1 ? "" : "s");
            stopping = 1;
            deadline = s_now() + o->stop_timeout_s;
            for (int i = 0; i < n; i++)
                if (slots[i].pid)
                    kill(slots[i].pid, SIGTERM);
        } else if (!killed) {
            s_log(o, 1, "second %s: killing the children now", strsignal(sig));
            hurried = 1;
            deadline = 0;
        }
    }
    free(slots);
    sigprocmask(SIG_SETMASK, &oldmask, NULL);
    s_log(o, 2, "stopped");
    if (config_error)
        return 2;
    return (killed || failures) ? 1 : 0;
}
