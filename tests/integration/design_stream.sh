#!/bin/sh
# design_stream.sh - the tables of design studies (an L27 with its ANOVA,
# a robust inner x outer study with SN ratios, an interaction and
# probability-weighted means, a Sobol study) are built from what the broker
# accumulates as rows arrive, without reading a row back: identical with
# one worker and with two (jobs of 3 rows, so results arrive interleaved
# and out of order), and identical to the tables `analyze-study` computes
# from the rows read back from the store. Then a broker stopped in the
# middle of the robust study: after the restart the stored rows go to the
# accumulators again and the tables are the same, still without a row
# read back.
. "$(dirname "$0")/worker_lib.inc"

t_start_broker ds --set max_rows_per_job=3 --set first_rows_per_job=3 ||
    { t_fail "the broker starts and writes its endpoints file"; t_done; exit 1; }
t_ok "the broker starts and writes its endpoints file"
t_spec_l27 "$T_DIR/oa.json" it-ds-l27
cat >"$T_DIR/rob.json" <<'SPEC'
{ "name": "it-ds-robust", "kind": "robust", "model": "sumsq6",
  "inner": { "array": "L8", "columns": [1, 2], "factors": [
    { "name": "x1", "levels": [0, 1] }, { "name": "x2", "levels": [0, 2] } ] },
  "factors": [ { "name": "x3", "dist": "gamma", "shape": 3, "scale": 0.5 },
               { "name": "x4", "dist": "weibull", "shape": 1.5, "scale": 2 } ],
  "design": { "array": "L9" },
  "analysis": { "interactions": [["x1", "x2"]], "weighted_mean": true,
                "sn": [ { "type": "smaller" }, { "type": "nominal", "target": 4 } ] } }
SPEC
cat >"$T_DIR/sobol.json" <<'SPEC'
{ "name": "it-ds-sobol", "kind": "sobol", "model": "sumsq6",
  "factors": [ { "name": "x1", "dist": "normal", "sigma": 1 },
               { "name": "x2", "dist": "uniform", "lo": 0, "hi": 2 } ],
  "design": { "samples": 100, "seed": 3 } }
SPEC
tables() { t_client --json results "$1" | jq -S '.tables' >"$2"; }

# one worker, then two
for n in 1 2; do
    t_start_workers w$n $n
    for k in oa rob sobol; do
        id=$(t_submit "$T_DIR/$k.json")
        t_need "$id" "the $k study is accepted (see the broker log)"
        t_wait "$id"
        t_check "$n worker(s): the $k study is done" [ "$(t_state "$id")" = done ]
        tables "$id" "$T_DIR/$k.$n"
        eval "id_${k}_$n=$id"
    done
    t_stop "$T_WORKER_PID"
    t_check "the $n-worker host stops with status 0" [ $? -eq 0 ]
done
t_check "the L27 has its ANOVA of latitude" \
    [ "$(jq '[.sections[] | select(.kind == "anova" and .response == "latitude")] | length' "$T_DIR/oa.1")" = 1 ]
t_check "the robust study has its tables and weighted means" \
    [ "$(jq '[.sections[] | select(.kind == "robust" or .kind == "weighted_mean")] | length' "$T_DIR/rob.1")" = 2 ]
t_check "the Sobol study has its indices" \
    [ "$(jq '[.sections[] | select(.kind == "sobol")] | length' "$T_DIR/sobol.1")" = 1 ]
for k in oa rob sobol; do
    eval "id=\$id_${k}_2"
    t_check "$k: tables with one worker = tables with two workers" t_same "$T_DIR/$k.1" "$T_DIR/$k.2"
    t_check "$k: the tables were made without reading a row back" \
        grep -q "study $id \".*\": tables .* (0 rows read back)" "$T_DIR/ds-broker.log"
    t_client analyze-study "$id" >"$T_DIR/an-$k.out" 2>&1
    t_check "$k: analyze-study reads the rows back" [ $? -eq 0 ]
    tables "$id" "$T_DIR/$k.back"
    t_check "$k: tables streamed = tables from the rows read back" \
        t_same "$T_DIR/$k.2" "$T_DIR/$k.back"
done
t_stop "$T_BROKER_PID"

# stopped mid-study (the worker throttled: each row sleeps 0.1 s, so after
# 12 rows at least 6 s of the study are left), resumed on the same store
# by a new broker and two workers
t_start_broker rs --set max_rows_per_job=3 --set first_rows_per_job=3 --set commit_ms=50 ||
    t_fail "the broker starts again"
t_start_workers rs1 1 --set row_delay_us=100000
id=$(t_submit "$T_DIR/rob.json")
t_need "$id" "the robust study is accepted again"
i=0
while [ $i -lt 1200 ]; do
    d=$(t_field "$id" rows_done)
    [ -n "$d" ] && [ "$d" -ge 12 ] && break
    sleep 0.05; i=$((i + 1))
done
t_stop "$T_WORKER_PID"
done_before=$(t_field "$id" rows_done)
t_stop "$T_BROKER_PID"
t_check "the broker stopped in the middle of the study ($done_before of 72 rows)" \
    test "$done_before" -ge 12 -a "$done_before" -lt 72
t_start_broker rs || t_fail "the broker restarts on the store"
t_start_workers rs2 2
t_wait "$id"
t_check "after the restart the study is done" [ "$(t_state "$id")" = done ]
tables "$id" "$T_DIR/rob.restart"
t_check "tables after a restart = tables of an undisturbed run" t_same "$T_DIR/rob.1" "$T_DIR/rob.restart"
t_check "the resumed study's tables were made without reading a row back" \
    grep -q "study $id \".*\": tables .* (0 rows read back)" "$T_DIR/rs-broker.log"
t_done
