#!/bin/sh
# integrity_quarantine_gap.sh - between a worker's first job timeout and
# its quarantine it gets no new job while it still holds one. Built step
# by step, nothing raced: a mute worker (capacity 2) is the only worker
# that flies the study, which is one job of 100 rows (job A); a bystander
# that flies no model keeps the quarantine from being waived. A times out
# (the worker never answers): its 100 rows come back one isolation level
# up, in jobs of at most 64 rows, so the dispatch that follows in the same
# turn has two jobs for the mute worker's two free slots. It gets the
# first (job B, 64 rows: one timeout alone is not a verdict), and while it
# holds B, not the second (36 rows), although a slot is free and it is not
# yet quarantined; B's lease ends a whole job_timeout_ms after A's, and
# only then is it quarantined. An honest worker started after the
# quarantine flies the rest: every row once, the rows and tables equal a
# run of the same spec by the honest worker alone. Without the rule the
# mute worker took the 36 rows too (3 jobs, 3 re-queues).
. tests/integration/reliability_lib.inc
r_need_server
rogue=$R_TOOLS/rogue
[ -x "$rogue" ] || r_skip_all "tests/tools/rogue not built"
r_must "broker starts" r_start_broker gap --set job_timeout_ms=1500 \
    --set first_rows_per_job=100 --set max_rows_per_job=100 --set quarantine_ms=600000
log=$R_DIR/gap-broker.log
# wait_for FILE PATTERN COUNT: until FILE has COUNT lines matching PATTERN (at most 120 s)
wait_for() {
    i=0
    until [ "$(grep -c "$2" "$1" 2>/dev/null)" -ge "$3" ] || [ $i -ge 1200 ]; do
        sleep 0.1; i=$((i + 1))
    done
    [ "$(grep -c "$2" "$1" 2>/dev/null)" -ge "$3" ]
}
"$rogue" bystander --endpoint "$R_WORKERS" --seconds 600 >"$R_DIR/bystander.out" 2>&1 &
R_PIDS="$R_PIDS $!"
r_must "a bystander that flies no model is a worker" \
    wait_for "$log" "ready: capacity 1, no model this broker has" 1
"$rogue" mute --endpoint "$R_WORKERS" --seconds 600 >"$R_DIR/mute.out" 2>&1 &
R_PIDS="$R_PIDS $!"
r_must "the mute worker is ready" wait_for "$log" "ready: capacity 2, models" 1
r_spec "$R_DIR/gap.json" gap 100 61 1
id=$(r_submit "$R_DIR/gap.json")
r_must "study submitted (id $id)" [ -n "$id" ]
r_must "the mute worker is quarantined" wait_for "$log" "quarantined for 600.0 s" 1
# its second job was sent a whole job_timeout_ms before: it has it by now, and any
# third job sent with it
wait_for "$R_DIR/mute.out" '^job ' 2
sed 's/^/# mute: /' "$R_DIR/mute.out"
grep -E "re-queued|quarantined" "$log" | sed 's/^/# broker: /'
a=$(sed -n '1s/^job \([0-9]*\): 100 rows from 0$/\1/p' "$R_DIR/mute.out")
b=$(sed -n '2s/^job \([0-9]*\): 64 rows from [0-9]*$/\1/p' "$R_DIR/mute.out")
r_check "its first job had the study's 100 rows (job ${a:-?})" [ -n "$a" ]
r_check "timed out, its rows came back as two jobs; it got the first (job ${b:-?}, 64 rows)" \
    [ -n "$b" ]
held=$(grep -c '^job ' "$R_DIR/mute.out")
r_check "and, holding that one, not the other (it got $held jobs; 2 expected)" [ "$held" -eq 2 ]
suspect="job \($a\|$b\) (study $id, [0-9]* rows) re-queued.*the worker is suspect"
r_check "both went back uncharged (the worker is suspect)" [ "$(grep -c "$suspect" "$log")" -eq 2 ]
r_check "no other job was re-queued" [ "$(grep -c "re-queued" "$log")" -eq 2 ]
r_check "the quarantine came with the second timeout" \
    grep -q "quarantined for 600.0 s: 2 jobs in a row timed out" "$log"

r_start_workers honest 1
st=$(r_wait "$id" 120)
r_check "the honest worker completes the study ($st)" [ "$st" = done ]
r_rows "$id" "$R_DIR/gap.csv"
r_diag "rows: $(r_row_stats "$R_DIR/gap.csv")"
r_check "every row stored once, all ok ($(r_status_counts "$R_DIR/gap.csv"))" \
    [ "$(r_row_stats "$R_DIR/gap.csv"), $(r_status_counts "$R_DIR/gap.csv")" = \
      "rows 100 distinct 100 duplicates 0, ok 100" ]
# the same spec again, flown by the honest worker alone (the mute one is quarantined)
ref=$(r_submit "$R_DIR/gap.json")
st=$(r_wait "$ref" 120)
r_check "a reference run of the same spec completes ($st)" [ "$st" = done ]
r_rows "$ref" "$R_DIR/ref.csv"
r_check "rows identical to the reference run" r_same "$R_DIR/ref.csv" "$R_DIR/gap.csv"
tables() { r_client --json results "$1" 2>/dev/null | jq -S '.tables' >"$2"; }
tables "$id" "$R_DIR/gap.tables"
tables "$ref" "$R_DIR/ref.tables"
n=$(jq 'length' "$R_DIR/gap.tables" 2>/dev/null)
r_check "tables (${n:-0} entries) identical to the reference run" \
    sh -c '[ "${1:-0}" -gt 0 ] && cmp -s "$2" "$3"' - "$n" "$R_DIR/gap.tables" "$R_DIR/ref.tables"
r_check "the quarantined worker got no job after" \
    [ "$(grep -c '^job ' "$R_DIR/mute.out")" -eq "$held" ]
r_stop "$R_WORKER_PID"
r_stop "$R_BROKER_PID"
[ "$R_FAILED" -eq 0 ]
