#!/bin/sh
# worker_supervisor.sh - tsimoa-worker's parent without a broker: it forks
# N children, restarts one killed with SIGKILL, limits the restart rate,
# and stops on SIGTERM (children exit, status 0) and on SIGINT.
. "$(dirname "$0")/worker_lib.inc"

T_WORKERS=tcp://127.0.0.1:1 # nobody there: children keep trying to reach it
t_start_workers sup 3 --set restart_max=2 --set restart_window_s=30 -v
parent=$T_WORKER_PID
t_check "the parent forks 3 children" t_wait_children "$parent" 3
victim=$(t_children "$parent" | head -n 1)
kill -KILL "$victim"
t_check "a child killed with SIGKILL is replaced" t_wait_children "$parent" 3
if t_children "$parent" | grep -qx "$victim"; then
    t_fail "the replacement has a new pid"
else
    t_ok "the replacement has a new pid"
fi
t_check "the parent logged the death" grep -q "killed by signal 9" "$T_DIR/sup-worker.log"

# another slot (the oldest pid is an original child, not the replacement)
# has its own restart budget
victim2=$(t_children "$parent" | head -n 1)
kill -KILL "$victim2"
t_check "another slot is restarted too" t_wait_children "$parent" 3

t_stop "$parent"
rc=$?
t_check "SIGTERM: the parent exits 0 (got $rc)" [ $rc -eq 0 ]
t_check "no child is left behind" [ -z "$(t_children "$parent")" ]
t_check "the parent logged the stop" grep -q "Terminated: stopping 3 workers" "$T_DIR/sup-worker.log"

# a crashing slot is rate-limited: restart_max=1 means no restart within
# the window after the first death
t_start_workers rate 1 --set restart_max=1 --set restart_window_s=60
parent=$T_WORKER_PID
t_wait_children "$parent" 1
kill -KILL "$(t_children "$parent")"
# once the supervisor has seen the death (it logs the delay), no child may
# come back within the 60 s window
i=0
until grep -q "next in" "$T_DIR/rate-worker.log" || [ $i -ge 600 ]; do sleep 0.1; i=$((i + 1)); done
t_check "the delay is logged" grep -q "next in" "$T_DIR/rate-worker.log"
t_check "past restart_max the next restart waits for the window" [ -z "$(t_children "$parent")" ]
kill -INT "$parent"
i=0
while kill -0 "$parent" 2>/dev/null && [ $i -lt 600 ]; do sleep 0.1; i=$((i + 1)); done
t_check "SIGINT stops a parent that waits for a restart" [ $i -lt 600 ]

# nice: the children run at the niceness asked for, the parent at its own
t_start_workers nice 2 --set nice=7
parent=$T_WORKER_PID
t_wait_children "$parent" 2
ni() { awk '{ sub(/^.*\) /, ""); print $17 }' "/proc/$1/stat"; } # field 19 of stat
# the children renice themselves first thing: wait (up to 60 s) until
# every one has (not a guess at how long that takes)
reniced() { # PARENT STEPS
    for _k in $(t_children "$1"); do [ $(($(ni "$_k") - $(ni "$1"))) -eq "$2" ] || return 1; done
}
i=0
until reniced "$parent" 7 || [ $i -ge 600 ]; do sleep 0.1; i=$((i + 1)); done
base=$(ni "$parent")
kids=""
for k in $(t_children "$parent"); do kids="$kids $(($(ni "$k") - base))"; done
t_check "nice=7: both children 7 steps nicer than the parent (got$kids)" [ "$kids" = " 7 7" ]
t_stop "$parent"
t_start_workers nicedef 1
parent=$T_WORKER_PID
t_wait_children "$parent" 1
i=0
until reniced "$parent" 10 || [ $i -ge 600 ]; do sleep 0.1; i=$((i + 1)); done
k=$(t_children "$parent")
t_check "by default the children are 10 steps nicer (got $(($(ni "$k") - $(ni "$parent"))))" \
    [ $(($(ni "$k") - $(ni "$parent"))) -eq 10 ]
t_stop "$parent"
"$TSIMOA_BIN/tsimoa-worker" --set nice=20 2>"$T_DIR/err"
rc=$?
t_check "nice=20 is refused with exit 2 (got $rc)" [ $rc -eq 2 ]
t_check "the message gives the range" grep -q "nice takes a whole number from 0 to 19" "$T_DIR/err"

"$TSIMOA_BIN/tsimoa-worker" -n 0 2>"$T_DIR/err"
rc=$?
t_check "-n 0 is refused with exit 2 (got $rc)" [ $rc -eq 2 ]
t_check "the message names the key" grep -q "children" "$T_DIR/err"
"$TSIMOA_BIN/tsimoa-worker" --config /nonexistent.conf 2>"$T_DIR/err"
rc=$?
t_check "a missing config file exits 2 (got $rc)" [ $rc -eq 2 ]

# configuration errors end the host with exit 2 and the message, instead of
# a child restarted forever: an unusable secret key (read by the parent
# before any child), and an endpoint every child fails to connect to
# (the child exits 78, the supervisor stops). timeout: a host restarting
# children forever fails here instead of hanging the suite.
"$TSIMOA_BIN/tsimoa" keygen --dir "$T_DIR" wk >/dev/null 2>&1
chmod 644 "$T_DIR/wk.key"
timeout 120 "$TSIMOA_BIN/tsimoa-worker" -n 2 --set curve_secret_key="$T_DIR/wk.key" \
    --set curve_broker_key="$T_DIR/wk.pub" >"$T_DIR/out" 2>"$T_DIR/err"
rc=$?
t_check "a secret key others can read: the host exits 2 (got $rc)" [ $rc -eq 2 ]
t_check "... naming the file and the fix" grep -q "wk.key.*chmod 600" "$T_DIR/err"
echo "not a key" >"$T_DIR/bad.key"
chmod 600 "$T_DIR/bad.key"
timeout 120 "$TSIMOA_BIN/tsimoa-worker" -n 2 --set curve_secret_key="$T_DIR/bad.key" \
    --set curve_broker_key="$T_DIR/wk.pub" >"$T_DIR/out" 2>"$T_DIR/err"
rc=$?
t_check "a key file that holds no key: exit 2 (got $rc)" [ $rc -eq 2 ]
t_check "... naming the file" grep -q "bad.key" "$T_DIR/err"
timeout 120 "$TSIMOA_BIN/tsimoa-worker" -n 2 --broker tcp://127.0.0.1:noport >"$T_DIR/out" 2>"$T_DIR/err"
rc=$?
t_check "a tcp port that is not a number: exit 2 before any child (got $rc)" \
    sh -c "[ $rc -eq 2 ] && grep -q \"port 'noport' is not;\" '$T_DIR/err' && ! grep -q supervising '$T_DIR/err'"
# an IPv6 address without its ']': libzmq would take it and never connect
# (the children would wait for the broker forever), on the command line or
# in worker.conf
timeout 20 "$TSIMOA_BIN/tsimoa-worker" -n 2 --broker 'tcp://[::1:5556' >"$T_DIR/out" 2>"$T_DIR/err"
rc=$?
t_check "--broker tcp://[::1:5556: exit 2 before any child (got $rc)" \
    sh -c "[ $rc -eq 2 ] && ! grep -q supervising '$T_DIR/err'"
t_check "... naming the endpoint and the fix ($(head -c 200 "$T_DIR/err"))" \
    sh -c "grep -qF \"(got 'tcp://[::1:5556': the IPv6 address has no closing ']'\" '$T_DIR/err' &&
           grep -qF 'tcp://[::1]:PORT' '$T_DIR/err'"
timeout 20 "$TSIMOA_BIN/tsimoa-worker" -n 2 --broker 'tcp://::1:5556' >"$T_DIR/out" 2>"$T_DIR/err"
rc=$?
t_check "--broker tcp://::1:5556 (no brackets): exit 2 before any child (got $rc)" \
    sh -c "[ $rc -eq 2 ] && ! grep -q supervising '$T_DIR/err' &&
           grep -qF \"(got 'tcp://::1:5556': an IPv6 address not in brackets\" '$T_DIR/err' &&
           grep -qF 'tcp://[::1]:PORT' '$T_DIR/err'"
printf 'broker = tcp://[]:5556\n' >"$T_DIR/v6.conf"
timeout 20 "$TSIMOA_BIN/tsimoa-worker" -n 2 --config "$T_DIR/v6.conf" >"$T_DIR/out" 2>"$T_DIR/err"
rc=$?
t_check "broker = tcp://[]:5556 in worker.conf: exit 2, saying why (got $rc)" \
    sh -c "[ $rc -eq 2 ] && grep -q 'v6.conf.*the brackets hold no address' '$T_DIR/err' &&
           ! grep -q supervising '$T_DIR/err'"
# a transport libzmq does not know passes the configuration and fails in
# every child's zmq_connect
timeout 120 "$TSIMOA_BIN/tsimoa-worker" -n 2 --broker foo://x >"$T_DIR/out" 2>"$T_DIR/err"
rc=$?
t_check "an endpoint no child can connect to: exit 2, no restarts (got $rc)" [ $rc -eq 2 ]
t_check "... with the child's reason" grep -q "cannot connect to foo://x" "$T_DIR/err"
t_check "... and the supervisor's" grep -q "cannot work with this configuration" "$T_DIR/err"
t_check "... and no child was restarted" sh -c "! grep -q 'restarting it' '$T_DIR/err'"
t_done
