#!/bin/sh
# worker_heartbeat.sh - a worker adopts the broker's heartbeat interval and
# liveness wherever in the broker's own ranges (heartbeat_ms 10..3600000,
# liveness 1..1000) they lie, not only inside the worker's (100..60000,
# 1..100). Each study is one job that flies 6 s (300 rows, row_delay_us
# 20000, one child), longer by construction than the time after which the
# side that did not adopt would give up on the other:
# - broker heartbeat_ms 50 x liveness 100 = 5 s, worker heartbeat_ms 60000:
#   a worker that kept its own interval would send nothing for 6 s and be
#   removed as silent;
# - broker heartbeat_ms 120000 x liveness 1, worker heartbeat_ms 2500: a
#   worker that kept its own interval would hear nothing for 6 s, give the
#   broker up after 2.5 s and reconnect.
. "$(dirname "$0")/worker_lib.inc"

# fast: a broker heartbeat below the worker's range
t_start_broker fast --admin none --set heartbeat_ms=50 --set liveness=100
t_check "the broker with heartbeat_ms 50 is up" [ -n "$T_CLIENTS" ]
t_start_workers fast 1 --set heartbeat_ms=60000 --set row_delay_us=20000
t_spec_mc "$T_DIR/fast.json" it-heartbeat-fast 300 21
id=$(t_submit "$T_DIR/fast.json")
t_need "$id" "the study is taken"
t_wait "$id"
t_check "the study is done" [ "$(t_state "$id")" = done ]
t_check "the broker never took the worker for silent" \
    sh -c "! grep -q 'silent for' '$T_DIR/fast-broker.log'"
t_check "the broker has the worker it started with" \
    [ "$(grep -c ' ready: ' "$T_DIR/fast-broker.log")" -eq 1 ]
t_stop "$T_WORKER_PID"
t_check "the worker host stops with status 0" [ $? -eq 0 ]
t_stop "$T_BROKER_PID"

# slow: a broker heartbeat above the worker's range
t_start_broker slow --admin none --set heartbeat_ms=120000 --set liveness=1
t_check "the broker with heartbeat_ms 120000 is up" [ -n "$T_CLIENTS" ]
t_start_workers slow 1 --set heartbeat_ms=2500 --set row_delay_us=20000
t_spec_mc "$T_DIR/slow.json" it-heartbeat-slow 300 22
id=$(t_submit "$T_DIR/slow.json")
t_need "$id" "the study is taken"
t_wait "$id"
t_check "the study is done" [ "$(t_state "$id")" = done ]
t_check "the worker never gave the broker up" \
    sh -c "! grep -q 'no word from the broker' '$T_DIR/slow-worker.log'"
t_check "the broker has the worker it started with" \
    [ "$(grep -c ' ready: ' "$T_DIR/slow-broker.log")" -eq 1 ]
t_stop "$T_WORKER_PID"
t_check "the worker host stops with status 0" [ $? -eq 0 ]
t_done
