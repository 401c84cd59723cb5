#!/bin/sh
# worker_stall.sh - a stopped machine is no dead broker, seen from the
# worker: the broker and the worker host (its supervisor and child), the
# child connected and idle after a first study, are stopped (SIGSTOP, as a
# paused or starved machine stops them) for 8 s, longer than heartbeat
# 1000 ms x liveness 5. The worker is continued first; the broker stays
# stopped until the worker has logged what it made of the pause, so the
# broker cannot speak first by construction. The worker did not listen
# meanwhile, so it holds none of that silence against the broker: it says
# so, does not take the broker for lost and does not reconnect (it took
# the broker for lost the moment it woke), and a study submitted after the
# pause ends with every row on the same connection.
. "$(dirname "$0")/worker_lib.inc"

t_start_broker sw --set heartbeat_ms=1000 --set liveness=5 ||
    { t_fail "the broker starts"; t_done; exit 1; }
t_ok "the broker starts"
B=$T_BROKER_PID
t_start_workers sw 1
W=$T_WORKER_PID
t_check "the worker host forks its child" t_wait_children "$W" 1
child=$(t_children "$W")
t_spec_mc "$T_DIR/first.json" it-wstall-first 100 3
id1=$(t_submit "$T_DIR/first.json")
t_need "$id1" "a first study is accepted"
t_wait "$id1"
t_check "and ends done: the worker is connected (and now idle)" [ "$(t_state "$id1")" = done ]
kill -STOP "$B" "$W" $child
sleep 8
kill -CONT $child "$W"
# the worker's first look after the pause tells: either line, at once
L=$T_DIR/sw-worker.log
i=0
while ! grep -q 'did not look at the broker for\|no word from the broker' "$L" && [ $i -lt 100 ]; do
    sleep 0.1; i=$((i + 1))
done
kill -CONT "$B"
t_check "the worker says why it waives the silence" \
    grep -q 'did not look at the broker for [0-9.]* s' "$L"
t_check "the worker did not take the broker for lost" sh -c "! grep -q 'no word from the broker' '$L'"
t_spec_mc "$T_DIR/study.json" it-wstall 1000 7
id=$(t_submit "$T_DIR/study.json")
t_need "$id" "a study after the pause is accepted"
t_wait "$id"
t_check "and ends done" [ "$(t_state "$id")" = done ]
t_check "with every row ($(t_field "$id" rows_done) of 1000)" [ "$(t_field "$id" rows_done)" = 1000 ]
t_check "on the first connection (the broker saw one ready)" \
    [ "$(grep -c ' ready: capacity' "$T_DIR/sw-broker.log")" = 1 ]
t_check "no word from the broker was missed afterwards" sh -c "! grep -q 'no word from the broker' '$L'"
t_check "the broker kept the worker (it removed none)" \
    sh -c "! grep -q 'worker [0-9a-f]* removed' '$T_DIR/sw-broker.log'"
t_check "no sanitizer report" sh -c "! grep -q 'runtime error\|AddressSanitizer\|LeakSanitizer' '$L'"
t_done
