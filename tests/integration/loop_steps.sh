#!/bin/sh
# loop_steps.sh - the broker times every step of its loop and reports the
# ones that hold it longer than slow_step_ms (10 ms):
#  1. each status reply made slow by construction (status_delay_us: the
#     loop sleeps 30 ms before each one), polled by two clients for a
#     second: the log names the step's kind ("client request status") and
#     how long it held the loop (>= 30 ms), in few lines (at most one per
#     kind per 10 s, the rest counted), and the summary at stop counts every
#     one of them;
#  2. slow_step_ms must be at least 1: a broker started with 0 refuses to
#     start and names the key.
set -u
: "${TSIMOA_BIN:?set TSIMOA_BIN}"
. "$(dirname "$0")/reliability_lib.inc"
r_need_server
load=$R_TOOLS/statusload
[ -x "$load" ] || r_skip_all "tests/tools/statusload is not built (make tests)"
ev() { eval "$1"; }
R_TIMEOUT=30000

# --- 1. slow status replies are reported ----------------------------------
r_spec "$R_DIR/s.json" steps 100 71
r_must "broker starts (status replies slowed to 30 ms)" r_start_broker slow --set status_delay_us=30000
id=$(r_submit "$R_DIR/s.json")
r_check "a study is queued (no workers)" ev '[ -n "$id" ] && [ "$(r_state "$id")" = queued ]'
t0=$(date +%s)
"$load" --endpoint "$R_CLIENTS" --study "$id" --clients 2 --hz 20 --seconds 1 >"$R_DIR/load.out" 2>&1
t1=$(date +%s)
sed 's/^/# /' "$R_DIR/load.out"
req=$(sed -n 's/.* requests \([0-9]*\) .*/\1/p' "$R_DIR/load.out")
rep=$(sed -n 's/.* replies \([0-9]*\) .*/\1/p' "$R_DIR/load.out")
r_check "the clients were answered (${rep:-0} of ${req:-0} requests)" ev '[ "${rep:-0}" -ge 5 ]'
log=$R_DIR/slow-broker.log
first=$(grep -m 1 'slow loop step: client request status held the loop' "$log")
echo "# $first"
ms=$(echo "$first" | sed -n 's/.* held the loop \([0-9.]*\) ms.*/\1/p')
r_check "the log names the slow step's kind and its time (${ms:-?} ms >= 30)" \
    ev 'awk -v m="${ms:-0}" "BEGIN { exit !(m >= 30) }"'
lines=$(grep -c 'slow loop step: client request status' "$log")
most=$((2 + 2 * (t1 - t0 + 10) / 10))
r_check "rate-limited: $lines lines for ${rep:-0} slow steps (at most $most in $((t1 - t0)) s)" \
    ev '[ "$lines" -ge 1 ] && [ "$lines" -le "$most" ] && [ "$lines" -lt "${rep:-0}" ]'
# the same counts over the wire: tsimoa ping (steps of the loop, the whole
# turns apart)
r_client ping >"$R_DIR/ping.out" 2>&1
r_client --json ping >"$R_DIR/ping.json" 2>&1
sed 's/^/# /' "$R_DIR/ping.out"
ps=$(sed -n 's/.*; \([0-9]*\) slow loop steps since it started, the longest \([0-9.]*\) ms.*/\1 \2/p' "$R_DIR/ping.out")
pj=$(tr -d ' \t\n' <"$R_DIR/ping.json" | sed -n 's/.*"slow_steps":\([0-9]*\).*/\1/p')
r_check "ping tells the slow steps (${ps:-none}; --json ${pj:-none}), at least the status replies, the longest >= 30 ms" \
    ev '[ -n "$ps" ] && [ "${ps%% *}" -ge $((rep + 1)) ] && [ "$pj" -ge "${ps%% *}" ] && awk -v m="${ps#* }" "BEGIN { exit !(m >= 30) }"'
r_stop "$R_BROKER_PID"
sum=$(grep 'loop: client request status:' "$log" | tail -n 1)
echo "# $sum"
k=$(echo "$sum" | sed -n 's/.*: \([0-9]*\) steps over slow_step_ms 10 since the start.*/\1/p')
# every status request was slow: the clients' (answered while they ran or
# in their drain) and the one that checked the study was queued
r_check "the summary at stop counts every slow status reply (${k:-?}; $((rep + 1))..$((req + 1)))" \
    ev '[ -n "$k" ] && [ "$k" -ge $((rep + 1)) ] && [ "$k" -le $((req + 1)) ]'

# --- 2. the bound is checked ----------------------------------------------
"$TSIMOA_BIN/tsimoa-broker" --db "$R_DIR/bad.db" --clients 'tcp://127.0.0.1:*' \
    --workers 'tcp://127.0.0.1:*' --set slow_step_ms=0 >"$R_DIR/bad.out" 2>&1
rc=$?
sed 's/^/# /' "$R_DIR/bad.out"
r_check "slow_step_ms=0 is refused (exit $rc) naming the key" \
    ev '[ $rc -ne 0 ] && grep -q slow_step_ms "$R_DIR/bad.out"'
[ "$R_FAILED" -eq 0 ]
