#!/bin/sh
# integrity_leases.sh - results count only from the lease holder. A peer
# that never said ready sends a complete 27-row result (outputs 1e308 and
# NaN): nothing is stored, the refusal is logged once for that peer, and
# the peer is dropped after max_refused_results. A worker answers its job
# with a row it was not given, under another study's id and for a job it
# never had: all refused; its genuine answer then lands and the rows equal
# an undisturbed run. A worker that reports NaN outputs for rows the model
# says flew normally gets those rows recorded as failed (invalid_output).
. tests/integration/reliability_lib.inc
r_need_server
rogue=$R_TOOLS/rogue
[ -x "$rogue" ] || r_skip_all "tests/tools/rogue not built"
r_spec "$R_DIR/l27.json" l27 27 27 1
r_must "undisturbed reference run completes" r_reference ref "$R_DIR/l27.json" 120

r_must "broker starts" r_start_broker lease --set max_refused_results=4
log=$R_DIR/lease-broker.log
id=$(r_submit "$R_DIR/l27.json")
r_must "study submitted (id $id)" [ -n "$id" ]
"$rogue" forge --endpoint "$R_WORKERS" --study "$id" --rows 27 --repeat 6 >"$R_DIR/forge.out" 2>&1
sed 's/^/# forge: /' "$R_DIR/forge.out"
done0=$(r_field "$id" rows_done)
r_check "a peer that never said ready stored no row (rows done: ${done0:-?} of 27)" [ "${done0:-1}" = 0 ]
r_check "the study is still queued ($(r_state "$id"))" [ "$(r_state "$id")" = queued ]
n=$(grep -c "refused a result from peer" "$log")
r_check "the refusal is logged once for that peer ($n lines)" [ "$n" -eq 1 ]
r_check "the peer is dropped after 4 refused results" grep -q "dropped after 4 refused results" "$log"
r_check "and told so" grep -q "disconnect: dropped after 4 refused results" "$R_DIR/forge.out"

"$rogue" liar --endpoint "$R_WORKERS" --seconds 3 >"$R_DIR/liar.out" 2>&1 &
liar=$!
R_PIDS="$R_PIDS $liar"
st=$(r_wait "$id" 60)
wait "$liar" 2>/dev/null
sed 's/^/# liar: /' "$R_DIR/liar.out"
r_check "the liar lied about its job" grep -q "lied 3 times" "$R_DIR/liar.out"
r_check "its lies were refused (one log line for it)" \
    [ "$(grep -c "refused a result from worker" "$log")" -eq 1 ]
r_check "a row outside the job was named" grep -q "which is not one of that job's" "$log"
r_check "its genuine result landed: the study is done ($st)" [ "$st" = done ]
r_check "27 of 27 rows, none failed" \
    [ "$(r_field "$id" rows_done)/$(r_field "$id" rows_failed)" = 27/0 ]
r_rows "$id" "$R_DIR/lease.csv"
r_check "rows identical to an undisturbed run" r_same "$R_DIR/ref.csv" "$R_DIR/lease.csv"

# NaN outputs on rows whose status is normal
r_spec "$R_DIR/nan.json" nan 27 28 1
id2=$(r_submit "$R_DIR/nan.json")
"$rogue" nan --endpoint "$R_WORKERS" --seconds 3 >"$R_DIR/nan.out" 2>&1 &
nanw=$!
R_PIDS="$R_PIDS $nanw"
st=$(r_wait "$id2" 60)
wait "$nanw" 2>/dev/null
sed 's/^/# nan: /' "$R_DIR/nan.out"
r_rows "$id2" "$R_DIR/nan.csv"
counts=$(r_status_counts "$R_DIR/nan.csv")
r_check "rows with NaN outputs but a normal status are failed, not ok ($st: $counts)" \
    [ "$counts" = "invalid_output 27" ]
r_check "the reason names the output" grep -q "is nan although the model reported a normal flight" "$R_DIR/nan.csv"
r_stop "$R_BROKER_PID"
[ "$R_FAILED" -eq 0 ]
