#!/bin/sh
# limits.sh - the configured limits (broker.conf: max_rows_per_study,
# max_studies_queued, max_msg_bytes) are enforced with a clear error that
# names the limit, and the broker keeps serving afterwards; max_rows_per_job
# caps every job.
. tests/integration/reliability_lib.inc
r_need_server
r_must "broker starts with small limits" r_start_broker lim --set max_rows_per_study=1000 \
    --set max_studies_queued=2 --set max_msg_bytes=65536
r_spec "$R_DIR/big.json" big 5000 1 1
r_client submit "$R_DIR/big.json" >"$R_DIR/big.out" 2>&1
rc=$?
r_diag "5000 rows over max_rows_per_study=1000: exit $rc: $(head -n 1 "$R_DIR/big.out")"
r_check "a study over max_rows_per_study is refused by the broker (exit 4)" [ $rc -eq 4 ]
r_check "... with a message naming the limit" grep -qi "max_rows_per_study\|rows" "$R_DIR/big.out"
# a spec larger than max_msg_bytes: padded description
{ printf '{"description":"'; head -c 100000 /dev/zero | tr '\0' x; printf '",'
  tail -c +2 "$R_DIR/big.json" | sed 's/"samples": 5000/"samples": 10/'; } >"$R_DIR/pad.json"
r_client submit "$R_DIR/pad.json" >"$R_DIR/pad.out" 2>&1
rc=$?
r_diag "a 100 kB spec over max_msg_bytes=65536: exit $rc: $(head -n 1 "$R_DIR/pad.out")"
r_check "a message over max_msg_bytes gets the broker's error, not a hang (exit $rc)" [ $rc -eq 4 ]
r_check "... and the fix: raise max_msg_bytes or split the study" \
    grep -q "pad.json is [0-9]* bytes, more than the broker's max_msg_bytes allows: raise max_msg_bytes in its broker.conf" "$R_DIR/pad.out"
# over 16 MiB and over twice max_msg_bytes: the broker drops it unread, no
# answer comes; the client names the likely cause and the fix
{ printf '{"description":"'; head -c 17000000 /dev/zero | tr '\0' x; printf '",'
  tail -c +2 "$R_DIR/big.json" | sed 's/"samples": 5000/"samples": 10/'; } >"$R_DIR/pad17.json"
R_TIMEOUT=2000 r_client submit "$R_DIR/pad17.json" >"$R_DIR/pad17.out" 2>&1
rc=$?
rm -f "$R_DIR/pad17.json"
r_diag "a 17 MB spec over twice max_msg_bytes=65536: exit $rc: $(tail -n 1 "$R_DIR/pad17.out")"
r_check "a 17 MB spec the broker drops: no answer (exit $rc), with the size and the fix" \
    sh -c "[ $rc -eq 3 ] && grep -q 'pad17.json is [0-9]* bytes, more than the default max_msg_bytes (16 MiB): a broker drops a message over twice its max_msg_bytes without an answer' '$R_DIR/pad17.out' &&
           grep -q 'raise max_msg_bytes' '$R_DIR/pad17.out'"
# no workers: studies stay queued; the third is over max_studies_queued=2
r_spec "$R_DIR/q.json" q 10 2 1
a=$(r_submit "$R_DIR/q.json"); b=$(r_submit "$R_DIR/q.json")
r_client submit "$R_DIR/q.json" >"$R_DIR/q3.out" 2>&1
rc=$?
r_diag "third queued study: exit $rc: $(head -n 1 "$R_DIR/q3.out")"
r_check "two studies queued ($a, $b), the third refused (exit 4)" \
    sh -c "[ -n '$a' ] && [ -n '$b' ] && [ $rc -eq 4 ]"
r_check "the broker keeps serving" r_client ping
r_start_workers lim 1
sa=$(r_wait "$a" 600); sb=$(r_wait "$b" 600)
r_check "both queued studies complete ($sa, $sb)" sh -c "[ '$sa' = done ] && [ '$sb' = done ]"
r_stop "$R_WORKER_PID"
r_stop "$R_BROKER_PID"

# max_rows_per_job: no job is larger, even for a worker
# that asks for more
r_must "broker starts with max_rows_per_job=50" r_start_broker job --set max_rows_per_job=50 \
    --set min_rows_per_job=1 --set first_rows_per_job=50 --log-level debug
r_start_workers job 2 --set max_rows=1000
r_spec "$R_DIR/jobs.json" jobs 1000 3 1
id=$(r_submit "$R_DIR/jobs.json")
st=$(r_wait "$id" 600)
sizes=$(sed -n 's/.*job [0-9]*: study [0-9]*, \([0-9]*\) rows from.*/\1/p' "$R_DIR/job-broker.log" | sort -n | uniq -c | tr -s ' \n' ' ')
r_diag "job sizes (count size): $sizes"
biggest=$(sed -n 's/.*job [0-9]*: study [0-9]*, \([0-9]*\) rows from.*/\1/p' "$R_DIR/job-broker.log" | sort -n | tail -n 1)
r_check "the study completes ($st) in jobs of at most 50 rows (largest ${biggest:-none})" \
    sh -c "[ '$st' = done ] && [ -n '$biggest' ] && [ '$biggest' -le 50 ]"
r_rows "$id" "$R_DIR/jobs.csv"
r_check "all its 1000 rows come back, each once ($(r_row_stats "$R_DIR/jobs.csv"))" \
    [ "$(r_row_stats "$R_DIR/jobs.csv")" = "rows 1000 distinct 1000 duplicates 0" ]
r_stop "$R_WORKER_PID"
r_stop "$R_BROKER_PID"
[ "$R_FAILED" -eq 0 ]
