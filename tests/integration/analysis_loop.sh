#!/bin/sh
# analysis_loop.sh - the tables of a study are the same bits however it was
# flown and read, and the broker's loop answers while a large study is
# analysed:
#  1. one MC study (sumsq6) flown by one worker, then by two: the stored
#     tables (streamed as rows arrived) are identical, and identical to those
#     `analyze-study` computes from the rows read back from the store;
#  2. a 10^6-row study whose analysis is held by construction until the test
#     lets it go (analysis_hold: the analysis thread, its tables built,
#     waits until a file exists, which the test creates once its polling is
#     over; nothing depends on how fast the analysis is or how it reads):
#     status polled every 20 ms for 4 s meanwhile, every answer within 100
#     ms of an idle broker's answer to a request sent with it (the machine's
#     own stalls are not the broker's) and none lost, the study still
#     analysing when the polling ends, no
#     worker reconnects and none is dropped; its tables equal the readback
#     ones.
#  3. a broker stopped while it analyses (held the same way, never let go):
#     after the restart the study is analysed again and gets the same
#     tables as in 1.
# ANALYSIS_ROWS overrides the large study's rows (default 1000000).
set -u
: "${TSIMOA_BIN:?set TSIMOA_BIN}"
. "$(dirname "$0")/reliability_lib.inc"
r_need_server
load=$R_TOOLS/statusload
[ -x "$load" ] || r_skip_all "tests/tools/statusload is not built (make tests)"
big=${ANALYSIS_ROWS:-1000000}
ev() { eval "$1"; }
R_TIMEOUT=30000

spec() { # FILE NAME ROWS SEED [EXTRA: more top-level keys, from a comma]
    cat >"$1" <<SPEC
{"name": "$2", "kind": "mc", "model": "sumsq6",
 "factors": [{"name": "x1", "dist": "normal", "sigma": 1}, {"name": "x2", "dist": "normal", "sigma": 1},
             {"name": "x3", "dist": "uniform", "lo": -1, "hi": 2}, {"name": "x4", "dist": "normal", "sigma": 0.5}],
 "design": {"samples": $3, "seed": $4}${5:-}}
SPEC
}
# tables ID FILE: the stored tables of a study (the "tables" object of
# results --json; the study's own record, with its times, left out)
tables() { r_client --json results "$1" 2>/dev/null | sed -n '/"tables":/,$p' >"$2"; }
workers_seen() { r_client --json ping 2>/dev/null | tr -d ' \t\n' | sed -n 's/.*"workers":\([0-9]*\).*/\1/p'; }
wait_workers() { # N
    i=0
    while [ "$(workers_seen)" != "$1" ] && [ $i -lt 600 ]; do sleep 0.05; i=$((i + 1)); done
    [ "$(workers_seen)" = "$1" ]
}

# --- 1. one worker, two workers, read back ----------------------------------
spec "$R_DIR/mid.json" mid 200000 31
r_must "broker starts" r_start_broker one
r_start_workers w1 1
wait_workers 1 || r_fail "one worker connects"
id1=$(r_submit "$R_DIR/mid.json")
r_check "the study flown by one worker is done" ev '[ "$(r_wait "$id1" 300)" = done ]'
w1=$R_WORKER_PID
r_start_workers w2 1
wait_workers 2 || r_fail "a second worker connects"
id2=$(r_submit "$R_DIR/mid.json")
r_check "the study flown by two workers is done" ev '[ "$(r_wait "$id2" 300)" = done ]'
r_stop "$R_WORKER_PID"
r_stop "$w1"
rows2=$(sed -n 's/.*stopped after [0-9]* jobs, \([0-9]*\) rows.*/\1/p' "$R_DIR/w2-worker.log")
r_check "the second worker flew rows of the second study (${rows2:-0} rows)" ev '[ "${rows2:-0}" -gt 0 ] && [ "${rows2:-0}" -lt 200000 ]'
tables "$id1" "$R_DIR/t1"
tables "$id2" "$R_DIR/t2"
r_check "the tables hold statistics with percentiles" ev 'grep -q "\"percentiles\"" "$R_DIR/t1"'
r_check "tables with one worker = tables with two workers" r_same "$R_DIR/t1" "$R_DIR/t2"
r_client analyze-study "$id2" >"$R_DIR/an.out" 2>&1
rc=$?
r_check "analyze-study reads the rows back (exit $rc)" ev '[ $rc -eq 0 ]'
tables "$id2" "$R_DIR/t2b"
r_check "tables streamed = tables from the rows read back" r_same "$R_DIR/t2" "$R_DIR/t2b"
r_stop "$R_BROKER_PID"

# --- 2. the loop answers while a large study is analysed -------------------
# its sensitivity section takes every row (not the default first 200 000):
# the analysis's largest work, done on its thread as the polling starts;
# then its tables wait for $go, created only after the polling and the
# check that the study was still analysing
spec "$R_DIR/big.json" big "$big" 32 ', "analysis": {"sensitivity_rows": "all"}'
go=$R_DIR/big.go
# an idle broker beside it, asked at the same moments: a reply slower than
# 100 ms is the busy broker's only when it took 100 ms more than the idle
# one's (what the machine does to both, e.g. every core taken by other
# work, is not the broker's loop)
r_must "an idle control broker starts" r_start_broker idle
ctl=$R_CLIENTS ctl_pid=$R_BROKER_PID
r_must "broker starts (analysis held until $go exists)" r_start_broker two --set "analysis_hold=$go"
r_start_workers big 2
wait_workers 2 || r_fail "two workers connect"
idb=$(r_submit "$R_DIR/big.json")
i=0
# (no state: the loop did not answer within R_TIMEOUT, e.g. held by the
# analysis, whose file comes only after the polling: stop waiting)
while ! r_message "$idb" | grep -q analysing && [ $i -lt 6000 ]; do
    case "$(r_state "$idb")" in done | failed | cancelled | '') break ;; esac
    sleep 0.05; i=$((i + 1))
done
r_check "the large study is being analysed ($(r_message "$idb"))" ev 'r_message "$idb" | grep -q analysing'
"$load" --endpoint "$R_CLIENTS" --study "$idb" --clients 1 --hz 50 --seconds 4 --slow-ms 100 \
    --control "$ctl" >"$R_DIR/load.out" 2>&1
still=$(r_message "$idb")
: >"$go"
sed 's/^/# /' "$R_DIR/load.out"
replies=$(sed -n 's/.* replies \([0-9]*\) .*/\1/p' "$R_DIR/load.out")
slow=$(sed -n 's/^statusload slow \([0-9]*\).*/\1/p' "$R_DIR/load.out")
beyond=$(sed -n 's/^statusload slow_beyond_control \([0-9]*\).*/\1/p' "$R_DIR/load.out")
r_check "status answered ${replies:-0} times in 4 s while analysing" ev '[ "${replies:-0}" -ge 100 ]'
r_check "no status answer 100 ms slower than the idle broker's, none lost (${beyond:-?}; ${slow:-?} over 100 ms)" \
    ev '[ "${beyond:-1}" = 0 ]'
r_check "the analysis was still running when the polling ended ($still)" ev 'echo "$still" | grep -q analysing'
r_check "the large study is done" ev '[ "$(r_wait "$idb" 600)" = done ]'
tables "$idb" "$R_DIR/tb"
r_check "no worker reconnected" ev '! grep -q "reconnecting" "$R_DIR/big-worker.log"'
r_check "no worker was dropped" ev '! grep -q "removed:" "$R_DIR/two-broker.log"'
r_check "the broker logged how long the tables took, and that they were held" \
    ev 'grep -q "tables ready .* after its last row (.*then held .* by analysis_hold)" "$R_DIR/two-broker.log"'
grep -h "tables ready" "$R_DIR/two-broker.log" | sed 's/^/# /'
r_stop "$R_WORKER_PID"
r_stop "$R_BROKER_PID"
r_stop "$ctl_pid"
# the same store without the hold: the rows read back give the same tables
r_must "broker restarts on the store" r_start_broker two
R_TIMEOUT=600000 r_client analyze-study "$idb" >/dev/null 2>&1
tables "$idb" "$R_DIR/tb2"
r_check "10^6-row tables streamed = tables from the rows read back" ev '[ -s "$R_DIR/tb" ] && cmp -s "$R_DIR/tb" "$R_DIR/tb2"'
r_stop "$R_BROKER_PID"

# --- 3. stopped while analysing, analysed again at the next start ----------
# the analysis held, its file never created: analysing when stopped, by construction
r_must "broker starts (analysis held)" r_start_broker three --set "analysis_hold=$R_DIR/three.go"
r_start_workers three 2
wait_workers 2 || r_fail "two workers connect"
id3=$(r_submit "$R_DIR/mid.json")
i=0
while ! r_message "$id3" | grep -q analysing && [ $i -lt 6000 ]; do
    case "$(r_state "$id3")" in done | failed | cancelled | '') break ;; esac
    sleep 0.05; i=$((i + 1))
done
r_check "the study is being analysed when the broker is stopped" ev 'r_message "$id3" | grep -q analysing'
r_stop "$R_WORKER_PID"
r_stop "$R_BROKER_PID"
r_must "broker restarts on the store" r_start_broker three
r_check "the study is analysed again and done" ev '[ "$(r_wait "$id3" 300)" = done ]'
tables "$id3" "$R_DIR/t3"
r_check "its tables equal those of the same study before" ev '[ -s "$R_DIR/t3" ] && cmp -s "$R_DIR/t1" "$R_DIR/t3"'
r_stop "$R_BROKER_PID"
[ "$R_FAILED" -eq 0 ]
