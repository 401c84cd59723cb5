#!/bin/sh
# worker_flood.sh - a broker that floods a worker child cannot make it
# hold more than a few messages: the child's receive queue is bounded by
# its capacity (worker/worker.c s_open: ZMQ_RCVHWM capacity + 8), so its
# memory is bounded by that many messages of max_msg_bytes, and what a
# broker sends beyond them waits in the broker's own queue. A fake broker
# (tests/tools/fakebroker) hands the child a job throttled to 10 s (20
# rows x 500 ms) and, while the child flies it, sends 300 messages of
# 1 040 000 bytes (under the child's max_msg_bytes, 1 MiB), as fast as
# the child's socket takes them. The child takes only a few (it took all
# 300, 300 MB, and its VmHWM grew by as much), its peak memory grows by
# less than 40 MB, and it answers the job and a sane job after the flood.
. "$(dirname "$0")/worker_lib.inc"
. "$(dirname "$0")/fakebroker_lib.inc"
GOOD='{"name":"h","kind":"mc","model":"sumsq6","factors":[{"name":"x1","dist":"normal","sigma":0.1}],"design":{"samples":100,"seed":1}}'
{
    echo R
    echo 'S {"v":4,"type":"heartbeat","interval_ms":1000,"liveness":1000}'
    echo "P $T_DIR/go"
    echo "S $(job 1 "$GOOD" '{"n":20,"ranges":[[0,20]]}' with-spec)"
    echo "F 300 1040000"
    echo "U result"
    echo "S $(job 2 "$GOOD" '{"n":10,"ranges":[[20,10]]}')"
    echo "U result"
} >"$T_DIR/script"

"$FB" --endpoint 'tcp://127.0.0.1:*' --endpoint-file "$T_DIR/ep" --script "$T_DIR/script" \
    --sndhwm 2 >"$T_DIR/fb.out" 2>&1 &
FB_PID=$!
T_PIDS="$T_PIDS $FB_PID"
i=0; while [ ! -s "$T_DIR/ep" ] && [ $i -lt 600 ]; do sleep 0.1; i=$((i + 1)); done
# ASan's quarantine would keep the freed messages resident: a small one
ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}quarantine_size_mb=8" \
    "$TSIMOA_BIN/tsimoa-worker" --broker "$(cat "$T_DIR/ep")" -n 1 --set max_msg_bytes=1048576 \
    --set row_delay_us=500000 >"$T_DIR/w-worker.log" 2>&1 &
W_PID=$!
T_PIDS="$T_PIDS $W_PID"
t_check "the worker host forks its child" t_wait_children "$W_PID" 1
child=$(t_children "$W_PID")
i=0; while ! grep -q '"type":"ready"' "$T_DIR/fb.out" 2>/dev/null && [ $i -lt 600 ]; do
    sleep 0.1; i=$((i + 1))
done
hwm() { sed -n 's/^VmHWM:[[:space:]]*\([0-9]*\) kB/\1/p' "/proc/$1/status"; }
before=$(hwm "$child")
touch "$T_DIR/go"
wait "$FB_PID"
fbrc=$?
after=$(hwm "$child")
t_stop "$W_PID"
wrc=$?
sed 's/^/# fakebroker: /' "$T_DIR/fb.out" | cut -c1-200
t_check "the fake broker's script ran to its end" [ "$fbrc" -eq 0 ]
t_check "the flood came while the child flew its job (before its result)" \
    sh -c "grep -n '^== flooded\|\"type\":\"result\",\"job\":\"1\"' '$T_DIR/fb.out' | head -1 | grep -q flooded"
taken=$(sed -n 's/^== flooded \([0-9]*\) of 300$/\1/p' "$T_DIR/fb.out")
t_check "the child's socket took few of the 300 messages ($taken)" [ "${taken:-300}" -lt 100 ]
t_diag "child VmHWM ${before} kB before the flood, ${after} kB after"
t_check "its peak memory grew by less than 40 MB ($(( (${after:-0} - ${before:-0}) / 1024 )) MB)" \
    [ $(( ${after:-999999} - ${before:-0} )) -lt 40960 ]
t_check "it answers the job flown through the flood" grep -q '"type":"result","job":"1"' "$T_DIR/fb.out"
t_check "and a job after it" grep -q '"type":"result","job":"2"' "$T_DIR/fb.out"
t_check "it dropped the flood as malformed" grep -q 'dropped a malformed message from the broker' "$T_DIR/w-worker.log"
t_check "it did not reconnect" sh -c "! grep -q 'no word from the broker' '$T_DIR/w-worker.log'"
t_check "the worker exits 0 (rc $wrc)" [ "$wrc" -eq 0 ]
t_check "no sanitizer report" sh -c "! grep -q 'runtime error\|AddressSanitizer\|LeakSanitizer' '$T_DIR/w-worker.log'"
t_done
