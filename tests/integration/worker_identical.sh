#!/bin/sh
# worker_identical.sh - a 1109-row Monte Carlo study (the report's SORT
# sample size) gives identical rows flown by one worker and by two: same
# row numbers, each once, same inputs, same outputs to the last bit.
. "$(dirname "$0")/worker_lib.inc"

# pages of at most 400 rows: the results of 1109 rows come in three pages
t_start_broker id --set max_rows_per_job=400 --set first_rows_per_job=400 || { t_fail "the broker starts and writes its endpoints file"; t_done; exit 1; }
t_ok "the broker starts and writes its endpoints file"
t_spec_mc "$T_DIR/mc.json" it-mc1109 1109 4242

t_start_workers one 1
id1=$(t_submit "$T_DIR/mc.json")
t_need "$id1" "submit answers with a study id (see the broker log)"
t_ok "submit answers with a study id ($id1)"
t_wait "$id1"
t_check "one worker: the study is done" [ "$(t_state "$id1")" = done ]
t_stop "$T_WORKER_PID"
t_check "the one-worker host stops with status 0" [ $? -eq 0 ]

t_start_workers two 2
id2=$(t_submit "$T_DIR/mc.json")
t_wait "$id2"
t_check "two workers: the study is done" [ "$(t_state "$id2")" = done ]

t_rows_sorted "$id1" "$T_DIR/rows1"
t_rows_sorted "$id2" "$T_DIR/rows2"
t_check "1109 rows with one worker" [ "$(wc -l <"$T_DIR/rows1")" -eq 1109 ]
t_check "1109 rows with two workers" [ "$(wc -l <"$T_DIR/rows2")" -eq 1109 ]
t_check "every row number once" [ "$(cut -d, -f1 "$T_DIR/rows2" | sort -u | wc -l)" -eq 1109 ]
t_check "rows identical to the last digit (%.17g) with one and with two workers" \
    t_same "$T_DIR/rows1" "$T_DIR/rows2"
t_client --json results "$id1" | jq -S '.tables' >"$T_DIR/tables1"
t_client --json results "$id2" | jq -S '.tables' >"$T_DIR/tables2"
t_check "the study has tables" [ "$(jq 'length' "$T_DIR/tables1")" -gt 0 ]
t_check "tables identical to the last digit with one and with two workers" \
    t_same "$T_DIR/tables1" "$T_DIR/tables2"
nlat=$(awk -F, '$2 == "ok"' "$T_DIR/rows2" | wc -l)
t_diag "rows that landed: $nlat of 1109"
t_check "the rows flew (most landed)" [ "$nlat" -gt 1000 ]
t_stop "$T_WORKER_PID"
t_check "the two-worker host stops with status 0" [ $? -eq 0 ]
t_done
