#!/bin/sh
# fault_worker_storm.sh - kill -9 a random worker child every 200 ms during
# a Monte Carlo study (the supervisor restarts it): the study completes,
# every row is stored exactly once, the rows are identical to an
# undisturbed run, the store passes PRAGMA integrity_check.
# Short: 5000 rows; long (TSIMOA_MODE=long): 200 000 rows.
# By construction, not by the machine's speed: the storm's workers are
# throttled (row_delay_us, sleep per row), so the study lasts seconds and
# the first kill lands mid-study; and a kill waits until the study made
# progress since the one before, so however slow the machine the kills
# cannot starve the study.
. tests/integration/reliability_lib.inc
r_need_server
rows=5000; delay=1000; limit=600
[ "$TSIMOA_MODE" = long ] && { rows=200000; delay=1000; limit=1800; }
r_spec "$R_DIR/storm.json" storm "$rows" 11 1

r_must "undisturbed reference run of $rows rows completes" \
    r_reference ref "$R_DIR/storm.json" "$limit"

r_must "broker starts" r_start_broker storm
r_start_workers storm 3 --set row_delay_us=$delay
id=$(r_submit "$R_DIR/storm.json")
r_must "storm study submitted (id $id)" [ -n "$id" ]
kills=0
t0=$(date +%s)
last=-1
while :; do
    case "$(r_state "$id")" in done | failed | cancelled) break ;; esac
    [ $(($(date +%s) - t0)) -gt "$limit" ] && break
    now=$(r_field "$id" rows_done)
    set -- $(r_children "$R_WORKER_PID")
    if [ $# -gt 0 ] && [ "${now:-$last}" != "$last" ]; then
        last=$now
        k=$(($(od -An -N2 -tu2 /dev/urandom | tr -d ' ') % $# + 1))
        eval victim=\${$k}
        kill -KILL "$victim" 2>/dev/null && kills=$((kills + 1))
    fi
    sleep 0.2
done
st=$(r_state "$id")
r_diag "kill storm: $kills worker children killed with SIGKILL, study $id $st after $(($(date +%s) - t0)) s"
r_check "storm study completes (state $st after $kills kills)" [ "$st" = done ]
r_check "at least one worker child was killed mid-study ($kills)" [ "$kills" -ge 1 ]
r_rows "$id" "$R_DIR/storm.csv"
stats=$(r_row_stats "$R_DIR/storm.csv")
r_diag "storm rows: $stats (expected $rows); $(r_status_counts "$R_DIR/storm.csv")"
r_check "every row stored exactly once ($stats)" [ "$stats" = "rows $rows distinct $rows duplicates 0" ]
r_check "no row given up on as lost ($(r_status_counts "$R_DIR/storm.csv"))" \
    sh -c "! cut -d, -f2 '$R_DIR/storm.csv' | grep -qx lost"
r_check "rows identical to the undisturbed run" r_same "$R_DIR/ref.csv" "$R_DIR/storm.csv"
# the supervisor rate-limits restarts (10 in 10 s, then it waits out the
# window): give it the window to bring every child back
for _ in $(seq 1 120); do
    set -- $(r_children "$R_WORKER_PID")
    [ $# -eq 3 ] && break
    sleep 0.5
done
set -- $(r_children "$R_WORKER_PID")
r_check "the supervisor restarted its children ($# of 3 alive)" [ $# -eq 3 ]
r_stop "$R_WORKER_PID"
r_stop "$R_BROKER_PID"
r_check "store integrity_check ok" [ "$(r_integrity "$R_DIR/storm.db")" = ok ]
[ "$R_FAILED" -eq 0 ]
