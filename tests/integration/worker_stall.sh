#!/bin/sh
# worker_stall.sh - a stopped machine is no dead broker, seen from the
# worker: the broker and the worker host (its supervisor and child) are
# stopped (SIGSTOP, as a paused or starved machine stops them) for 8 s,
# longer than heartbeat 1000 ms x liveness 5; the worker is continued
# first, and the broker only once the worker has said that it did not look
# at the broker for those seconds. The worker did not listen meanwhile, so
# it holds none of that silence against the broker: it does not take the
# broker for lost, does not reconnect, and the study ends with every row
# (it took the broker for lost the moment it woke, before the broker could
# speak).
. "$(dirname "$0")/worker_lib.inc"

t_start_broker sw --set heartbeat_ms=1000 --set liveness=5 --set first_rows_per_job=50 \
    --set max_rows_per_job=50 ||
    { t_fail "the broker starts"; t_done; exit 1; }
t_ok "the broker starts"
B=$T_BROKER_PID
# 1000 rows at 20 ms each in jobs of 50 (1 s): 20 s, the worker in a job
# when it is stopped
t_start_workers sw 1 --set row_delay_us=20000
W=$T_WORKER_PID
t_check "the worker host forks its child" t_wait_children "$W" 1
child=$(t_children "$W")
t_spec_mc "$T_DIR/study.json" it-wstall 1000 7
id=$(t_submit "$T_DIR/study.json")
t_need "$id" "the study is accepted"
i=0
while [ "$(t_field "$id" rows_done)" = 0 ] && [ $i -lt 600 ]; do sleep 0.1; i=$((i + 1)); done
t_check "rows are flowing before the stop" [ "$(t_field "$id" rows_done)" != 0 ]
t_check "and the study is not done" [ "$(t_state "$id")" = running ]
kill -STOP "$B" "$W" $child
sleep 8
kill -CONT $child "$W"
# the broker stays stopped until the worker has woken and looked (up to
# 10 s: without the rule the worker reconnects meanwhile, and this waits
# in vain)
L=$T_DIR/sw-worker.log
i=0
while ! grep -q 'did not look at the broker for' "$L" && [ $i -lt 100 ]; do
    sleep 0.1; i=$((i + 1))
done
kill -CONT "$B"
t_check "the worker says why it waived the silence" \
    grep -q 'did not look at the broker for [0-9.]* s' "$L"
t_wait "$id"
t_check "the study ends done" [ "$(t_state "$id")" = done ]
t_check "with every row ($(t_field "$id" rows_done) of 1000)" [ "$(t_field "$id" rows_done)" = 1000 ]
t_check "the worker did not take the broker for lost" sh -c "! grep -q 'no word from the broker' '$L'"
t_check "the broker kept the worker (no 'silent for' removal)" \
    sh -c "! grep -q 'removed: silent for' '$T_DIR/sw-broker.log'"
t_check "nothing was re-queued" sh -c "! grep -q 're-queued' '$T_DIR/sw-broker.log'"
t_check "no sanitizer report" sh -c "! grep -q 'runtime error\|AddressSanitizer\|LeakSanitizer' '$L'"
t_done
