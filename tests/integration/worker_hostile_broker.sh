#!/bin/sh
# worker_hostile_broker.sh - a worker facing a hostile broker
# (tests/tools/fakebroker, a scripted ROUTER): jobs it cannot fly get a
# reject naming why (rows past the study, a digest it was never sent, a
# spec that does not parse or names a model it lacks), malformed messages
# (overlapping or decreasing ranges, 0 or 10^9 rows, a spec that does not
# match its digest, study 0, unknown types, extra frames, an empty frame,
# garbage, a 1 MB disconnect reason) are dropped with a log line naming the
# problem, and the worker still flies a sane job afterwards; 3000 garbage
# frames more are logged one in 1000 past the first 20. Then a job of
# a quasi-random study (kind qmc) 2^53 rows long for its last rows, which
# the worker reaches only by stepping the sequence: it keeps heartbeating
# while it steps and gives the job up on SIGTERM, exiting 0. Before that a
# correlated Latin hypercube whose spec takes seconds to parse: the worker
# heartbeats while it parses.
. "$(dirname "$0")/worker_lib.inc"
. "$(dirname "$0")/fakebroker_lib.inc"
F='"factors":[{"name":"x1","dist":"normal","sigma":0.1}]'
GOOD='{"name":"h","kind":"mc","model":"sumsq6",'$F',"design":{"samples":100,"seed":1}}'
NOMODEL='{"name":"h","kind":"mc","model":"nosuchmodel",'$F',"design":{"samples":100}}'
QMC='{"name":"q","kind":"qmc","model":"sumsq6",'$F',"design":{"samples":9007199254740991,"points":"sobol"}}'
# 2 x 2 000 000 Iman-Conover strata: seconds to parse
CORR='{"name":"c","kind":"lhs","model":"sumsq6","factors":[{"name":"x1","dist":"normal","sigma":0.1},{"name":"x2","dist":"normal","sigma":0.1}],"correlations":[{"a":"x1","b":"x2","r":0.5}],"design":{"samples":2000000,"seed":1}}'
R10='{"n":10,"ranges":[[0,10]]}'
{
    echo R
    echo "S $(job 1 "$GOOD" "$R10" with-spec)"
    echo "U result"
    echo "S $(job 2 "$GOOD" '{"n":10,"ranges":[[95,10]]}')"
    echo "U reject"
    echo "S $(job 3 "$GOOD" '{"n":10,"ranges":[[0,5],[3,5]]}')"
    echo "S $(job 4 "$GOOD" '{"n":4,"ranges":[[10,2],[0,2]]}')"
    echo "S $(job 5 "$GOOD" '{"n":0,"ranges":[]}')"
    echo "S $(job 6 "$GOOD" '{"n":1000000000,"ranges":[[0,1000000000]]}')"
    echo "S $(job 7 "never sent" "$R10")"
    echo "U reject"
    echo "S $(job 8 '{"name": "x", "kind"' "$R10" with-spec)"
    echo "U reject"
    echo "S $(job 9 "$NOMODEL" "$R10" with-spec)"
    echo "U reject"
    echo "S $(job 10 "$GOOD" "$R10" with-spec | sed 's/"digest":"[0-9a-f]*"/"digest":"'"$(sha x)"'"/')"
    echo "S $(job 11 "$GOOD" "$R10" | sed 's/"study":"1"/"study":"0"/')"
    echo 'S {"v":4,"type":"frobnicate"}'
    echo 'S {"v":4,"type":"heartbeat","interval_ms":3600001}'
    echo "M $(job 12 "$GOOD" "$R10")"
    echo 'S data'
    echo 'E'
    printf 'S \001\377garbage\n'
    echo "S {\"v\":4,\"type\":\"disconnect\",\"message\":\"$(head -c 1048576 /dev/zero | tr '\0' x)\"}"
    echo "S $(job 13 "$GOOD" "$R10")"
    echo "U result"
    i=0; while [ $i -lt 3000 ]; do echo 'S garbage'; i=$((i + 1)); done
    echo "S $(job 16 "$GOOD" "$R10")"
    echo "U result"
    echo 'S {"v":4,"type":"heartbeat","interval_ms":200,"liveness":1000}'
    echo "# correlated lhs job sent"
    echo "S $(job 15 "$CORR" '{"n":1,"ranges":[[0,1]]}' with-spec)"
    echo "N heartbeat"; echo "N heartbeat"
    echo "# heartbeats while parsing"
    echo "U result"
    echo "# qmc job sent"
    echo "S $(job 14 "$QMC" '{"n":2,"ranges":[[9007199254740989,2]]}' with-spec)"
    echo "U heartbeat"; echo "U heartbeat"; echo "U heartbeat"; echo "U heartbeat"; echo "U heartbeat"
    echo "# heartbeats while stepping"
    echo "U reject"
} >"$T_DIR/script"

"$FB" --endpoint 'tcp://127.0.0.1:*' --endpoint-file "$T_DIR/ep" --script "$T_DIR/script" \
    >"$T_DIR/fb.out" 2>&1 &
FB_PID=$!
T_PIDS="$T_PIDS $FB_PID"
i=0; while [ ! -s "$T_DIR/ep" ] && [ $i -lt 600 ]; do sleep 0.1; i=$((i + 1)); done
"$TSIMOA_BIN/tsimoa-worker" --broker "$(cat "$T_DIR/ep")" -n 1 >"$T_DIR/w-worker.log" 2>&1 &
W_PID=$!
T_PIDS="$T_PIDS $W_PID"
# the worker is stopped while it steps (the script said so), and must
# give the job back
i=0; while ! grep -q '^# heartbeats while stepping' "$T_DIR/fb.out" 2>/dev/null && [ $i -lt 1200 ]; do
    sleep 0.1; i=$((i + 1))
done
t_stop "$W_PID"
wrc=$?
wait "$FB_PID"
fbrc=$?
sed 's/^/# fakebroker: /' "$T_DIR/fb.out" | cut -c1-200
t_check "the fake broker's script ran to its end" [ "$fbrc" -eq 0 ]
t_check "a sane job is flown" grep -q '"type":"result","job":"1"' "$T_DIR/fb.out"
t_check "rows past the study: reject bad_rows naming the row" \
    grep -q '"job":"2".*"code":"bad_rows".*row 104 is past the study.s 100 rows' "$T_DIR/fb.out"
t_check "a digest never sent: reject unknown_spec" grep -q '"job":"7".*"code":"unknown_spec"' "$T_DIR/fb.out"
t_check "a spec that does not parse: reject bad_spec" \
    grep -q '"job":"8".*"code":"bad_spec".*not valid JSON' "$T_DIR/fb.out"
t_check "a model the worker lacks: reject bad_spec naming it" \
    grep -q "\"job\":\"9\".*\"code\":\"bad_spec\".*unknown model 'nosuchmodel'" "$T_DIR/fb.out"
t_check "no answer to a malformed job" sh -c "! grep -q '\"job\":\"\(3\|4\|5\|6\|10\|11\|12\)\"' '$T_DIR/fb.out'"
L=$T_DIR/w-worker.log
for why in 'rows.ranges must be increasing and disjoint' 'rows.n = 1000000000 exceeds the limit' \
    'does not match field "digest"' 'field "study" is not an id ("0")' 'unknown message type "frobnicate"' \
    'interval_ms" must be an integer in 0..3600000' 'dropped a message of more than one frame' \
    'empty message' 'message is not valid JSON' 'field "message" is too long (1048576 bytes'; do
    t_check "logged: $why" grep -qF "$why" "$L"
done
t_check "the worker still flies a sane job after all that" grep -q '"type":"result","job":"13"' "$T_DIR/fb.out"
ndrop=$(grep -c 'dropped a\|ignored a' "$L")
t_check "3000 garbage frames more: the log thins out ($ndrop lines of drops)" [ "$ndrop" -le 30 ]
t_check "saying so" grep -q '(20 messages dropped on this connection: from now on one line in 1000)' "$L"
t_check "with the count" grep -q 'message is not valid JSON.*(3000 messages dropped on this connection)' "$L"
t_check "and flies the next sane job" grep -q '"type":"result","job":"16"' "$T_DIR/fb.out"
t_check "it heartbeats while parsing a spec that takes seconds (a correlated LHS)" \
    grep -q '^# heartbeats while parsing' "$T_DIR/fb.out"
t_check "and then flies its job" grep -q '"type":"result","job":"15"' "$T_DIR/fb.out"
t_check "it heartbeats while stepping a quasi-random sequence to far rows" \
    grep -q '^# heartbeats while stepping' "$T_DIR/fb.out"
t_check "SIGTERM while stepping: the worker exits 0 (rc $wrc)" [ "$wrc" -eq 0 ]
t_check "it logs the job given up" grep -q 'job 14 given up on the stop signal' "$L"
t_check "and gives it back: reject stopping (the rows not to blame)" \
    grep -q '"type":"reject","job":"14".*"code":"stopping"' "$T_DIR/fb.out"
t_check "no sanitizer report" sh -c "! grep -q 'runtime error\|AddressSanitizer\|LeakSanitizer' '$L'"
t_done
