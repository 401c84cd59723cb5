/* test_supervisor.c - the worker host's parent (worker/supervisor.h)
 * stopping children that do not stop: after a second signal it kills them
 * at once and says so; after stop_timeout_s it kills them and says that.
 *
 * Each test forks a supervisor whose one child ignores SIGTERM (so it is
 * still running whatever the machine's speed), reads the supervisor's log
 * from a pipe, and sends the signals once the log shows the state they
 * must find: nothing depends on timing. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include "worker/supervisor.h"

static int s_ready_fd = -1;

/* the child: ignores SIGTERM, says it runs, waits to be killed (and dies
 * with its parent if a test goes wrong) */
static int s_stubborn_child(int slot, void *arg)
{
    (void)slot;
    (void)arg;
    signal(SIGTERM, SIG_IGN);
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (write(s_ready_fd, "r", 1) != 1)
        return 1;
    for (;;)
        pause();
}

typedef struct {
    pid_t pid;   /* the supervisor */
    int log_fd;  /* its stderr */
    int ready_fd;
    char log[16384];
    size_t len;
} s_run;

static void s_start(s_run *r, int stop_timeout_s)
{
    int logp[2], readyp[2];
    assert_int_equal(pipe(logp), 0);
    assert_int_equal(pipe(readyp), 0);
    memset(r, 0, sizeof *r);
    fflush(NULL);
    r->pid = fork();
    assert_true(r->pid >= 0);
    if (r->pid == 0) {
        close(logp[0]);
        close(readyp[0]);
        dup2(logp[1], 2);
        close(logp[1]);
        s_ready_fd = readyp[1];
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        supervisor_opts o = { .children = 1, .restart_max = 10, .restart_window_s = 10,
                              .stop_timeout_s = stop_timeout_s, .log_level = 2 };
        char err[256];
        int rc = supervisor_run(&o, s_stubborn_child, NULL, err, sizeof err);
        _exit(rc < 0 ? 3 : rc);
    }
    close(logp[1]);
    close(readyp[1]);
    r->log_fd = logp[0];
    r->ready_fd = readyp[0];
    alarm(120); /* a safety net against a hang, not a timing */
    char c;
    assert_int_equal(read(r->ready_fd, &c, 1), 1); /* the child runs, SIGTERM ignored */
}

/* read the supervisor's log until it holds what (or, with what NULL, to
 * its end); returns whether it does */
static int s_read_until(s_run *r, const char *what)
{
    for (;;) {
        r->log[r->len] = '\0';
        if (what && strstr(r->log, what))
            return 1;
        if (r->len + 1 >= sizeof r->log)
            return 0;
        ssize_t k = read(r->log_fd, r->log + r->len, sizeof r->log - 1 - r->len);
        if (k <= 0)
            return what == NULL;
        r->len += (size_t)k;
    }
}

static int s_finish(s_run *r)
{
    int status = 0;
    assert_true(s_read_until(r, NULL));
    assert_int_equal(waitpid(r->pid, &status, 0), r->pid);
    alarm(0);
    close(r->log_fd);
    close(r->ready_fd);
    assert_true(WIFEXITED(status));
    return WEXITSTATUS(status);
}

static void a_second_signal_should_kill_at_once_and_say_so(void **state)
{
    (void)state;
    s_run r;
    s_start(&r, 3600); /* the grace time cannot run out during the test */
    kill(r.pid, SIGTERM);
    assert_true(s_read_until(&r, "stopping 1 worker"));
    kill(r.pid, SIGTERM);
    int rc = s_finish(&r);
    assert_int_equal(rc, 1); /* a child had to be killed */
    assert_non_null(strstr(r.log, "second Terminated: killing the children now"));
    /* not the grace time's message: 3600 s did not pass */
    if (strstr(r.log, "still running after"))
        fail_msg("the log claims the grace time ran out after a second signal:\n%s", r.log);
}

static void the_grace_time_should_kill_and_say_so(void **state)
{
    (void)state;
    s_run r;
    s_start(&r, 1);
    kill(r.pid, SIGTERM);
    int rc = s_finish(&r); /* the child ignores SIGTERM: still running after 1 s */
    assert_int_equal(rc, 1);
    assert_non_null(strstr(r.log, "children still running after 1 s: killing them"));
    assert_null(strstr(r.log, "second"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(a_second_signal_should_kill_at_once_and_say_so),
        cmocka_unit_test(the_grace_time_should_kill_and_say_so),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
