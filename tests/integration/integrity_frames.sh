#!/bin/sh
# integrity_frames.sh - protocol version 3 against a worker that holds the
# lease (tests/tools/rogue frames, one violation per job): a result whose
# data frame is missing, doubled, 8 bytes short or long, holds an infinity
# or a status byte naming no status is malformed - the worker is dropped,
# its job goes back to the queue, nothing of it is stored; a result with a
# row outside the lease and a reject for a job it never had are refused;
# "unknown_spec" for a job sent without the spec brings the spec with the
# next job. A worker that rejects every job (it cannot parse the spec) gets
# one job of the study and no more, and a real worker flies the study. The
# rows of both studies equal an undisturbed run's.
. tests/integration/reliability_lib.inc
r_need_server
rogue=$R_TOOLS/rogue
[ -x "$rogue" ] || r_skip_all "tests/tools/rogue not built"
r_spec "$R_DIR/s.json" frames 60 61 1
r_must "undisturbed reference run completes" r_reference ref "$R_DIR/s.json" 120

# jobs of 4 rows: 15 jobs, enough for every violation and honest ones
r_must "broker starts" r_start_broker frames --set max_refused_results=10 \
    --set first_rows_per_job=4 --set min_rows_per_job=4 --set max_rows_per_job=4
log=$R_DIR/frames-broker.log
id=$(r_submit "$R_DIR/s.json")
r_must "study submitted (id $id)" [ -n "$id" ]
"$rogue" frames --endpoint "$R_WORKERS" --seconds 3 >"$R_DIR/frames.out" 2>&1
sed 's/^/# rogue: /' "$R_DIR/frames.out"
st=$(r_wait "$id" 60)
r_check "the rogue broke all 9 rules" grep -q "violation 8:" "$R_DIR/frames.out"
for why in "the data frame has 0 bytes" "2 frames after the header" "bytes; 4 rows x 9 outputs x 8" \
    "infinite output" "names no entry of \"statuses\"" "which is not one of that job's"; do
    r_check "the broker said why: $why" grep -q "$why" "$log"
done
# refusals after the first are counted, not logged: the forged reject
# shows in what did not happen - the rogue was not excluded from its study
r_check "the reject for a job it never had was refused" \
    sh -c "! grep -q 'cannot fly study $id ' '$log'"
n=$(grep -c "malformed message from worker" "$log")
r_check "six malformed results, six times dropped ($n)" [ "$n" -eq 6 ]
r_check "the rogue was told each time (disconnect lines: $(grep -c '^disconnect' "$R_DIR/frames.out"))" \
    [ "$(grep -c '^disconnect' "$R_DIR/frames.out")" -eq 6 ]
r_check "\"unknown_spec\": the spec came with the next job" \
    grep -q "spec sent again with job" "$R_DIR/frames.out"
r_check "the study is done ($st) with 60 of 60 rows, none failed" \
    [ "$st/$(r_field "$id" rows_done)/$(r_field "$id" rows_failed)" = done/60/0 ]
r_rows "$id" "$R_DIR/frames.csv"
r_check "rows identical to an undisturbed run" r_same "$R_DIR/ref.csv" "$R_DIR/frames.csv"

# a worker that cannot parse the spec: one job, then the study is not its
"$rogue" rejecter --endpoint "$R_WORKERS" --seconds 2 >"$R_DIR/rejecter.out" 2>&1 &
rej=$!
R_PIDS="$R_PIDS $rej"
id2=$(r_submit "$R_DIR/s.json")
i=0
while ! grep -q "cannot fly study $id2" "$log" && [ $i -lt 600 ]; do sleep 0.1; i=$((i + 1)); done
r_check "the broker took the reject and says why" \
    grep -q "cannot fly study $id2 (bad_spec: rogue: this worker parses no spec)" "$log"
r_start_workers frames 1
st=$(r_wait "$id2" 120)
wait "$rej" 2>/dev/null
sed 's/^/# rejecter: /' "$R_DIR/rejecter.out"
r_check "the rejecting worker got one job of it" grep -qx "jobs 1" "$R_DIR/rejecter.out"
r_check "a real worker flew it: $st, $(r_field "$id2" rows_done) rows, $(r_field "$id2" rows_failed) failed" \
    [ "$st/$(r_field "$id2" rows_done)/$(r_field "$id2" rows_failed)" = done/60/0 ]
r_rows "$id2" "$R_DIR/rejected.csv"
r_check "its rows identical to an undisturbed run" r_same "$R_DIR/ref.csv" "$R_DIR/rejected.csv"
r_stop "$R_WORKER_PID"
r_stop "$R_BROKER_PID"
[ "$R_FAILED" -eq 0 ]
