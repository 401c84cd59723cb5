#!/bin/sh
# fault_batch.sh - a failed write of one study's result file rolls back the
# whole uncommitted batch, which holds other studies' rows too: every study
# that lost rows that way is failed with the reason, and its counts say what
# the store holds (never rows counted that are not stored, never a study
# "done" with rows missing). The broker runs with tests/preload/failio.so
# on study 2's result file only, and commit_ms = 60000, so the rows recorded
# since the last commit stay in the batch (nothing commits them before the
# fault: no study ends, no submit comes). The fault starts once study 1 has
# rows recorded, with throttled workers keeping both studies running.
. tests/integration/reliability_lib.inc
r_need_server
shim=$(cd "$TSIMOA_BIN/.." && pwd)/tests/preload/failio.so
[ -f "$shim" ] || r_skip_all "tests/preload/failio.so is not built (make tests)"
mkdir -p "$R_DIR/io"
FAILIO_PATH=$R_DIR/io/t.db.rows/2 FAILIO_FLAG=$R_DIR/io.fail
export FAILIO_PATH FAILIO_FLAG
R_BROKER_PRELOAD=$shim

rows=20000
# 2 children at 1 ms a row: at most 2000 rows a second for both studies,
# so each of them lasts at least 20 s; the batch stays far below the 2 MiB
# that would commit it early
r_spec "$R_DIR/a.json" a "$rows" 61 1
r_spec "$R_DIR/b.json" b "$rows" 62 1
r_start_broker io --db "$R_DIR/io/t.db" --set commit_ms=60000 ||
    { r_fail "broker starts with the shim"; exit 1; }
a=$(r_submit "$R_DIR/a.json")
b=$(r_submit "$R_DIR/b.json")
r_must "two studies submitted (ids $a and $b)" [ "$a.$b" = 1.2 ]
r_start_workers io 2 --set row_delay_us=1000

i=0
while [ "$(r_field "$a" rows_done)" = 0 ] && [ $i -lt 1200 ]; do sleep 0.1; i=$((i + 1)); done
done_a=$(r_field "$a" rows_done)
touch "$FAILIO_FLAG"
r_diag "study $b's result file failing (EIO) with $done_a rows of study $a recorded, uncommitted"
r_must "the fault came mid-study ($done_a of $rows rows of study $a)" \
    sh -c "[ '$done_a' -gt 0 ] && [ '$done_a' -lt $rows ]"

sa=$(r_wait "$a" 600)
sb=$(r_wait "$b" 600)
rm -f "$FAILIO_FLAG"
r_diag "study $a: $sa ($(r_message "$a")); study $b: $sb ($(r_message "$b"))"
r_check "broker alive" kill -0 "$R_BROKER_PID"
r_check "study $b, whose file failed, is failed with the store's reason" \
    sh -c "[ '$sb' = failed ] && echo '$(r_message "$b")' | grep -q 'the store failed while recording its results: .*failed'"
r_check "study $a, whose rows the rollback took, is failed with the store's reason" \
    sh -c "[ '$sa' = failed ] && echo '$(r_message "$a")' | grep -q 'the store failed while recording its results'"
for id in $a $b; do
    r_rows "$id" "$R_DIR/$id.csv"
    n=$(($(wc -l <"$R_DIR/$id.csv") - 1))
    c=$(r_field "$id" rows_done)
    r_diag "study $id: $c rows counted, $n stored"
    r_check "study $id counts the rows it stored ($c counted, $n stored)" [ "$c" = "$n" ]
done
r_stop "$R_WORKER_PID"
r_stop "$R_BROKER_PID"
r_check "store integrity" [ "$(r_integrity "$R_DIR/io/t.db")" = ok ]
[ "$R_FAILED" -eq 0 ]
