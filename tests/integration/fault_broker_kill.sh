#!/bin/sh
# fault_broker_kill.sh - SIGKILL the broker at random moments of a study
# (while submitting, dispatching, storing results, analysing) and restart
# it on the same store and ports each time: every study whose submit was
# answered completes, nothing is lost or duplicated, the rows equal an
# undisturbed run, PRAGMA integrity_check is ok.
# Short: 3 kills; long (TSIMOA_MODE=long): 20 kills. Each kill comes at
# most about 1 s of broker up time after the last start, and the throttled
# study needs 10 s of it at least.
. tests/integration/reliability_lib.inc
r_need_server
# the workers of the crash run are throttled (row_delay_us: each row takes
# at least 2 ms, in sleep, not CPU): the study lasts at least rows x 2 ms /
# 2 children of the broker's up time however fast the machine, so the
# kills land mid-study
rows=10000; delay=2000; nkill=3; limit=600
[ "$TSIMOA_MODE" = long ] && { rows=40000; delay=2000; nkill=20; limit=1800; }
r_spec "$R_DIR/crash.json" crash "$rows" 12 1
r_spec "$R_DIR/small.json" small 200 13 1

r_must "undisturbed reference run completes" r_reference ref "$R_DIR/crash.json" "$limit"

r_must "broker starts" r_start_broker crash
r_start_workers crash 2 --set row_delay_us=$delay
id=$(r_submit "$R_DIR/crash.json")
r_must "study submitted (id $id)" [ -n "$id" ]
ids="$id"
k=0
while [ "$k" -lt "$nkill" ]; do
    # a random moment: 50..1000 ms; every other kill lands during a submit
    ms=$(($(od -An -N2 -tu2 /dev/urandom | tr -d ' ') % 950 + 50))
    if [ $((k % 2)) -eq 1 ]; then
        R_TIMEOUT=3000 r_client submit "$R_DIR/small.json" >"$R_DIR/submit-$k.out" 2>&1 &
        sp=$!
    fi
    sleep "$(printf '0.%03d' "$ms")"
    kill -KILL "$R_BROKER_PID"
    wait "$R_BROKER_PID" 2>/dev/null
    k=$((k + 1))
    if [ $((k % 2)) -eq 0 ]; then
        wait "$sp" 2>/dev/null
        sid=$(sed -n 's/.* as study \([0-9][0-9]*\).*/\1/p' "$R_DIR/submit-$((k - 1)).out")
        [ -n "$sid" ] && ids="$ids $sid"
    fi
    r_start_broker crash || { r_fail "broker restart $k on the same store"; break; }
done
r_diag "broker killed $k times; studies whose submit was answered: $ids"
r_check "the kills came mid-study (state after the last restart: $(r_state "$id"))" \
    [ "$(r_state "$id")" != done ]
all_done=1
for s in $ids; do
    st=$(r_wait "$s" "$limit")
    [ "$st" = done ] || { all_done=0; r_diag "study $s ended $st"; }
done
r_check "every answered study completes after $k broker kills" [ "$all_done" -eq 1 ]
r_rows "$id" "$R_DIR/crash.csv"
stats=$(r_row_stats "$R_DIR/crash.csv")
r_diag "rows after $k kills: $stats (expected $rows); $(r_status_counts "$R_DIR/crash.csv")"
r_check "nothing lost or duplicated ($stats)" [ "$stats" = "rows $rows distinct $rows duplicates 0" ]
r_check "no row given up on as lost ($(r_status_counts "$R_DIR/crash.csv"))" \
    sh -c "! cut -d, -f2 '$R_DIR/crash.csv' | grep -qx lost"
r_check "rows identical to the undisturbed run" r_same "$R_DIR/ref.csv" "$R_DIR/crash.csv"
r_stop "$R_WORKER_PID"
r_stop "$R_BROKER_PID"
r_check "store integrity_check ok" [ "$(r_integrity "$R_DIR/crash.db")" = ok ]
[ "$R_FAILED" -eq 0 ]
