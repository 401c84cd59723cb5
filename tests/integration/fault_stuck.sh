#!/bin/sh
# fault_stuck.sh - a worker child that stops answering but keeps its
# connection (SIGSTOP) loses its lease: the study completes on the others
# and, once it resumes (SIGCONT), its late results are ignored as
# duplicates. A client that disappears mid-request (SIGKILL while waiting
# for results) does not block the broker.
. tests/integration/reliability_lib.inc
r_need_server
# the workers of the stuck run are throttled (row_delay_us: each row takes
# at least 1 ms, in sleep): the study lasts seconds however fast the
# machine, so the child is frozen mid-study, holding a job
rows=5000; delay=1000
[ "$TSIMOA_MODE" = long ] && { rows=30000; delay=200; }
r_spec "$R_DIR/stuck.json" stuck "$rows" 31 1
r_must "undisturbed reference run completes" r_reference ref "$R_DIR/stuck.json" 300

r_must "broker starts" r_start_broker stuck
r_start_workers stuck 2 --set row_delay_us=$delay
id=$(r_submit "$R_DIR/stuck.json")
# wait until rows are flowing, then freeze one child
i=0
while [ "$(r_field "$id" rows_done)" = 0 ] && [ $i -lt 600 ]; do sleep 0.1; i=$((i + 1)); done
set -- $(r_children "$R_WORKER_PID")
frozen=$1
kill -STOP "$frozen"
at_stop=$(r_field "$id" rows_done)
r_diag "worker child $frozen stopped (SIGSTOP) at $at_stop rows done"
r_check "the child was frozen mid-study ($at_stop of $rows rows done)" [ "${at_stop:-$rows}" -lt "$rows" ]
# clients that vanish mid-request: results of a running study, killed at once
for k in 1 2 3 4 5 6 7 8 9 10; do
    r_client results "$id" --csv >/dev/null 2>&1 &
    cp=$!
    sleep 0.02
    kill -KILL "$cp" 2>/dev/null
    wait "$cp" 2>/dev/null
done
r_check "the broker answers after 10 clients vanished mid-request" r_client ping
st=$(r_wait "$id" 300)
r_check "the study completes while one child is stuck (state $st)" [ "$st" = done ]
kill -CONT "$frozen"
# the resumed child finishes its job and sends the late result before it
# reads what the broker said meanwhile (disconnect, or nothing for a
# liveness period) and logs it: wait for that line (not a guess at how long
# it takes), then a moment for the broker to read the late result
i=0
until grep -q "broker said disconnect\|no word from the broker" "$R_DIR/stuck-worker.log" || [ $i -ge 600 ]; do
    sleep 0.1; i=$((i + 1))
done
sleep 1
r_rows "$id" "$R_DIR/stuck.csv"
stats=$(r_row_stats "$R_DIR/stuck.csv")
r_diag "rows: $stats (expected $rows); $(r_status_counts "$R_DIR/stuck.csv")"
r_check "every row once after the stuck child resumed ($stats)" \
    [ "$stats" = "rows $rows distinct $rows duplicates 0" ]
r_check "no row given up on as lost ($(r_status_counts "$R_DIR/stuck.csv"))" \
    sh -c "! cut -d, -f2 '$R_DIR/stuck.csv' | grep -qx lost"
r_check "rows identical to the undisturbed run" r_same "$R_DIR/ref.csv" "$R_DIR/stuck.csv"
r_stop "$R_WORKER_PID"
r_stop "$R_BROKER_PID"
[ "$R_FAILED" -eq 0 ]
