#!/bin/sh
# fault_storage_io.sh - the store's disk returns I/O errors mid-study: the
# broker runs with tests/preload/failio.so, which makes every write and sync
# of the store's files fail with EIO while a flag file exists. During the
# fault the broker must not crash; the study being recorded is marked
# failed with the reason; clients get answers (status, results of a study
# stored before, an error for a new submit); when the disk is healthy again
# new studies complete; what was stored passes PRAGMA integrity_check and,
# after a restart on the same store, the earlier study's rows are unchanged.
. tests/integration/reliability_lib.inc
r_need_server
shim=$(cd "$TSIMOA_BIN/.." && pwd)/tests/preload/failio.so
[ -f "$shim" ] || r_skip_all "tests/preload/failio.so is not built (make tests)"
mkdir -p "$R_DIR/io"
FAILIO_PATH=$R_DIR/io/ FAILIO_FLAG=$R_DIR/io.fail
export FAILIO_PATH FAILIO_FLAG
R_BROKER_PRELOAD=$shim

rows=200000; [ "$TSIMOA_MODE" = long ] && rows=1000000
# throttled workers (row_delay_us: each row takes at least 100 us, in
# sleep): the big study lasts at least rows x 100 us / 2 children however
# fast the machine, so the disk always fails while it is being recorded
r_spec "$R_DIR/small.json" small 2000 51 1
r_spec "$R_DIR/big.json" big "$rows" 52 1
# the broker's store lives in R_DIR/io/ (the shim's path)
r_start_broker io --db "$R_DIR/io/t.db" || { r_fail "broker starts with the shim"; exit 1; }
r_start_workers io 2 --set row_delay_us=100

a=$(r_submit "$R_DIR/small.json")
r_must "a first study completes before the fault (id $a)" [ "$(r_wait "$a" 600)" = done ]
r_rows "$a" "$R_DIR/a-before.csv"

b=$(r_submit "$R_DIR/big.json")
i=0
while [ "$(r_field "$b" rows_done)" = 0 ] && [ $i -lt 600 ]; do sleep 0.1; i=$((i + 1)); done
touch "$FAILIO_FLAG"
r_diag "disk failing (EIO) from $(r_field "$b" rows_done) of $rows rows done"
st=$(r_wait "$b" 600)
msg=$(r_message "$b")
r_diag "study $b: $st, message: $msg"
r_check "broker alive with the disk failing" kill -0 "$R_BROKER_PID"
r_check "the study being recorded is marked failed with the reason" \
    sh -c "[ '$st' = failed ] && echo '$msg' | grep -qi 'store'"
r_client status "$b" >/dev/null 2>&1
rc=$?
r_check "status of the failed study exits 1 (got $rc)" [ $rc -eq 1 ]
r_client results "$b" >/dev/null 2>&1
rc=$?
r_check "results of the failed study exits 1 (got $rc)" [ $rc -eq 1 ]
r_check "the broker keeps answering (ping)" r_client ping
r_check "the study stored before is still done" [ "$(r_state "$a")" = done ]
r_rows "$a" "$R_DIR/a-during.csv"
r_check "its rows are served unchanged during the fault" r_same "$R_DIR/a-before.csv" "$R_DIR/a-during.csv"
r_client submit "$R_DIR/small.json" >"$R_DIR/submit-fault.out" 2>&1
rc=$?
r_diag "submit with the disk failing: exit $rc: $(head -n 1 "$R_DIR/submit-fault.out")"
r_check "a submit with the disk failing gets an error answer (exit 4), not a timeout" [ $rc -eq 4 ]

rm -f "$FAILIO_FLAG"
r_diag "disk healthy again"
c=$(r_submit "$R_DIR/small.json")
cst=none
[ -n "$c" ] && cst=$(r_wait "$c" 600)
r_check "with the disk healthy again a new study completes (id $c, $cst)" [ "$cst" = done ]
r_rows "$c" "$R_DIR/c.csv"
r_check "and its rows equal those of the same study before the fault" \
    r_same "$R_DIR/a-before.csv" "$R_DIR/c.csv"

r_stop "$R_WORKER_PID"
r_stop "$R_BROKER_PID"
r_check "what is stored passes integrity_check" [ "$(r_integrity "$R_DIR/io/t.db")" = ok ]
r_start_broker io --db "$R_DIR/io/t.db" || { r_fail "broker restarts on the store"; exit 1; }
r_check "after a restart the first study is done" [ "$(r_state "$a")" = done ]
r_rows "$a" "$R_DIR/a-after.csv"
r_check "with the same rows" r_same "$R_DIR/a-before.csv" "$R_DIR/a-after.csv"
sb=$(r_state "$b")
r_check "the study hit by the fault is still failed, not resumed half-recorded (state $sb)" \
    [ "$sb" = failed ]
r_rows "$b" "$R_DIR/b.csv"
stats=$(r_row_stats "$R_DIR/b.csv")
r_diag "rows of the failed study kept: $stats"
n=$(echo "$stats" | awk '{ print $2 }'); d=$(echo "$stats" | awk '{ print $6 }')
r_check "the rows it kept are distinct ($stats)" [ "$d" = 0 ]
r_check "and fewer than the study's $rows" [ "$n" -lt "$rows" ]
r_stop "$R_BROKER_PID"
[ "$R_FAILED" -eq 0 ]
