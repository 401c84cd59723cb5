#!/bin/sh
# worker_kill9.sh - kill -9 of a worker child mid-study: the supervisor
# restarts it, the broker re-queues its rows, and the study completes with
# every row stored once and the same rows as an undisturbed run.
. "$(dirname "$0")/worker_lib.inc"

n=2000
[ "$TSIMOA_MODE" = long ] && n=20000
t_start_broker k9 --set heartbeat_ms=250
t_check "the broker is up" [ -n "$T_CLIENTS" ]
# throttled workers (row_delay_us: each row takes at least 2 ms, in sleep):
# the study lasts at least n x 2 ms / 2 children however fast the machine,
# so the kill after the first rows always lands mid-study
t_spec_mc "$T_DIR/mc.json" it-kill9 "$n" 99
delay=2000
[ "$TSIMOA_MODE" = long ] && delay=200
t_start_workers k9 2 --set max_rows=100 --set row_delay_us=$delay
parent=$T_WORKER_PID
t_wait_children "$parent" 2
id=$(t_submit "$T_DIR/mc.json")
t_need "$id" "submitted (see the broker log)"
t_ok "submitted ($id)"
i=0
while [ "$(t_field "$id" rows_done)" = 0 ] && [ $i -lt 200 ]; do sleep 0.05; i=$((i + 1)); done
victim=$(t_children "$parent" | head -n 1)
kill -KILL "$victim"
done_at_kill=$(t_field "$id" rows_done)
t_diag "killed child $victim at $done_at_kill of $n rows"
t_check "the kill came mid-study ($done_at_kill of $n rows done)" [ "${done_at_kill:-$n}" -lt "$n" ]
t_check "the supervisor restarts the child" t_wait_children "$parent" 2
t_wait "$id"
t_check "the study completes" [ "$(t_state "$id")" = done ]
t_check "rows_done = rows_total = $n" [ "$(t_field "$id" rows_done)" = "$n" -a "$(t_field "$id" rows_total)" = "$n" ]
t_rows_sorted "$id" "$T_DIR/rows"
t_check "$n rows stored" [ "$(wc -l <"$T_DIR/rows")" -eq "$n" ]
t_check "every row number once" [ "$(cut -d, -f1 "$T_DIR/rows" | sort -u | wc -l)" -eq "$n" ]
t_check "the supervisor logged the death" grep -q "killed by signal 9" "$T_DIR/k9-worker.log"

id2=$(t_submit "$T_DIR/mc.json")
t_wait "$id2"
t_rows_sorted "$id2" "$T_DIR/rows2"
t_check "the same rows as an undisturbed run" t_same "$T_DIR/rows" "$T_DIR/rows2"
t_stop "$parent"
t_check "the worker host stops with status 0" [ $? -eq 0 ]
t_done
