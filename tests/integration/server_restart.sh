#!/bin/sh
# server_restart.sh - the broker's store survives kill -9 and SIGTERM:
# a Monte Carlo study is interrupted by kill -9 of the broker
# mid-run, the broker is restarted on the same store and ports, the
# workers find it again, and the study completes with every row stored
# once, identical bit for bit to an undisturbed run of the same spec, the
# rows stored before the crash not flown again. Then SIGTERM mid-study:
# clean exit, consistent store, the study resumes and completes.
. "$(dirname "$0")/worker_lib.inc"

# The workers are throttled (row_delay_us: each row takes at least that
# long, in sleep, not CPU): a study lasts at least rows x delay / 2 s
# however fast the machine, so a kill after 10 % of the rows always comes
# with at least 5 s of the study left.
rows=60000; delay=200
[ "$TSIMOA_MODE" = long ] && { rows=300000; delay=40; }
spec="$T_DIR/mc.json"
sed -e "s/\"samples\": 1000/\"samples\": $rows/" -e 's/"name": "sec41-mc1"/"name": "restart-mc"/' \
    conf/studies/sec41_mc1.json >"$spec"
grep -q "\"samples\": $rows" "$spec" || { t_fail "could not make the test spec"; exit 1; }

# poll until the study has at least $2 rows done (or is done); prints rows_done
wait_rows() {
    _i=0
    while [ $_i -lt 600 ]; do
        _d=$(t_client --json status "$1" 2>/dev/null | sed -n 's/.*"rows_done":[^0-9]*\([0-9]*\).*/\1/p' | head -n 1)
        [ -n "$_d" ] && [ "$_d" -ge "$2" ] && { echo "$_d"; return 0; }
        sleep 0.05; _i=$((_i + 1))
    done
    echo "${_d:-0}"; return 1
}
wait_done() {
    _i=0
    while [ $_i -lt 1200 ]; do
        t_client status "$1" 2>/dev/null | grep -q ": done " && return 0
        sleep 0.1; _i=$((_i + 1))
    done
    return 1
}
dbq() { sqlite3 "$T_DIR/r.db" "$1"; }
# every row of a study with its inputs, status and outputs (full precision)
dump() { t_client results "$1" --csv >"$T_DIR/rows-$1.txt"; }
# rows stored for a study (chunks of consecutive rows)
nstored() { dbq "select coalesce(sum(n), 0) from results where study=$1"; }
# chunks of a study overlapping another chunk (must be 0)
overlaps() { dbq "select count(*) from results a join results b on a.study = b.study and a.first < b.first and b.first < a.first + a.n where a.study=$1"; }

t_check "broker starts on free ports and writes the endpoints file" t_start_broker r \
    --set heartbeat_ms=250 --set commit_ms=50
cl=$T_CLIENTS; wk=$T_WORKERS
t_start_workers r 2 --set heartbeat_ms=250 --set row_delay_us=$delay
id=$(t_client submit "$spec" | sed -n 's/.* as study \([0-9]*\).*/\1/p')
t_check "the study is accepted" test -n "$id"
before=$(wait_rows "$id" $((rows / 10)))
kill -KILL "$T_BROKER_PID"; wait "$T_BROKER_PID" 2>/dev/null
t_diag "broker killed with SIGKILL at about $before of $rows rows"
stored=$(nstored "$id")
t_check "the kill came mid-study ($stored of $rows rows stored)" test "$stored" -lt "$rows"
t_check "rows were stored before the crash ($stored)" test "$stored" -gt 0
t_check "the store is consistent after kill -9" test "$(dbq 'pragma integrity_check')" = ok

# restart on the same store and the same ports: the workers come back
t_start_broker r --clients "$cl" --workers "$wk" --set heartbeat_ms=250 --set commit_ms=50
t_need "$T_CLIENTS" "the broker restarts on the same store after kill -9"
t_check "the restarted broker resumes the study from the $stored stored rows" \
    grep -q "study $id .* resumed: $stored of $rows rows stored" "$T_DIR/r-broker.log"
t_check "the study completes after the restart" wait_done "$id"
t_check "every row is stored exactly once" \
    test "$(nstored "$id")|$(overlaps "$id")|$(dbq "select min(first), max(first + n) from results where study=$id")" = "$rows|0|0|$rows"
t_check "status counts every row" sh -c "'$TSIMOA_BIN/tsimoa' --broker '$cl' status $id | grep -q ' $rows/$rows rows'"

# the same spec undisturbed: identical rows, bit for bit
id2=$(t_client submit "$spec" | sed -n 's/.* as study \([0-9]*\).*/\1/p')
t_check "the undisturbed run completes" wait_done "$id2"
dump "$id"; dump "$id2"
t_check "the interrupted run's rows equal the undisturbed run's, bit for bit" \
    t_same "$T_DIR/rows-$id.txt" "$T_DIR/rows-$id2.txt"
t_check "and there are $rows of them" test "$(wc -l <"$T_DIR/rows-$id.txt")" -eq $((rows + 1))

# SIGTERM mid-study: clean stop, the study resumes afterwards
id3=$(t_client submit "$spec" | sed -n 's/.* as study \([0-9]*\).*/\1/p')
wait_rows "$id3" $((rows / 10)) >/dev/null
t_stop "$T_BROKER_PID"; rc=$?
t_check "SIGTERM stops the broker with status 0" test "$rc" = 0
t_check "it told the workers to disconnect" grep -q "telling [0-9]* workers to disconnect" "$T_DIR/r-broker.log"
t_check "the store is consistent after SIGTERM" test "$(dbq 'pragma integrity_check')" = ok
t_start_broker r --clients "$cl" --workers "$wk" --set heartbeat_ms=250
t_need "$T_CLIENTS" "the broker restarts on the same store after SIGTERM"
t_check "after SIGTERM the study resumes and completes" wait_done "$id3"
dump "$id3"
t_check "and its rows equal the undisturbed run's, bit for bit" \
    t_same "$T_DIR/rows-$id3.txt" "$T_DIR/rows-$id2.txt"
[ "$T_FAILED" -eq 0 ]
