#!/bin/sh
# integrity_store.sh - one broker per store. A second broker on the same
# --db exits non-zero naming the first one's pid; after the first is
# killed with SIGKILL the lock is gone with it and a new broker starts on
# the store at once. A store that holds overlapping result chunks (made
# here with sqlite3, as two brokers on one store once made them) is
# repaired at start: the first outcome of each row kept, the study
# analysed again, its rows served identical to before.
. tests/integration/reliability_lib.inc
r_need_server
r_quiet() { "$@" >/dev/null 2>&1; }
command -v sqlite3 >/dev/null || r_skip_all "sqlite3 (the command) is not installed"
r_spec "$R_DIR/one.json" one 300 41 1

r_must "first broker starts" r_start_broker one --set first_rows_per_job=40 --set max_rows_per_job=40
first=$R_BROKER_PID
"$TSIMOA_BIN/tsimoa-broker" --db "$R_DIR/one.db" --clients 'tcp://127.0.0.1:*' \
    --workers 'tcp://127.0.0.1:*' >"$R_DIR/second.out" 2>&1 &
second=$!
R_PIDS="$R_PIDS $second"
i=0
while kill -0 "$second" 2>/dev/null && [ $i -lt 200 ]; do sleep 0.05; i=$((i + 1)); done
if kill -0 "$second" 2>/dev/null; then
    r_diag "the second broker is still running after 10 s: stopping it"
    r_stop "$second"
    rc=0
else
    wait "$second"
    rc=$?
fi
sed 's/^/# second broker: /' "$R_DIR/second.out"
r_check "a second broker on the same store exits non-zero (exit $rc)" sh -c "[ $rc -ne 0 ] && [ $rc -ne 127 ]"
r_check "naming the store and the first broker's pid ($first)" \
    grep -q "store $R_DIR/one.db is in use by tsimoa-broker pid $first" "$R_DIR/second.out"
r_check "the first broker still serves" r_quiet r_client ping

r_start_workers one 2
id=$(r_submit "$R_DIR/one.json")
st=$(r_wait "$id" 120)
r_check "the study completes on the first broker ($st)" [ "$st" = done ]
r_rows "$id" "$R_DIR/before.csv"
kill -KILL "$first"; wait "$first" 2>/dev/null
r_stop "$R_WORKER_PID"
r_must "after a SIGKILL the next broker starts on the store (the lock died with its holder)" \
    r_start_broker one
r_check "and serves the study" r_rows "$id" "$R_DIR/after-kill.csv"
r_stop "$R_BROKER_PID"

# overlapping chunks, as two brokers on one store made them: a copy of the
# first chunk shifted by 3 rows (wrong values for rows 3..), and one past
# the study's end
db=$R_DIR/one.db
chunks0=$(sqlite3 "$db" "SELECT count(*) FROM results WHERE study=$id")
# (a chunk's bytes are in the study's file at off, or in out when off is NULL)
sqlite3 "$db" "INSERT INTO results(study, first, n, nout, out, off, bytes, sum) SELECT study,
               first + 3, n, nout, out, off, bytes, sum FROM results
               WHERE study=$id AND first=0;
               INSERT INTO results(study, first, n, nout, out) SELECT study, 298, 5, nout,
               zeroblob(5 * nout * 8) FROM results WHERE study=$id AND first=0;
               UPDATE studies SET rows_done = rows_done + 5 WHERE id=$id;"
over=$(sqlite3 "$db" "SELECT count(*) FROM results r WHERE study=$id AND EXISTS (SELECT 1
    FROM results p WHERE p.study=r.study AND p.first<r.first AND p.first+p.n>r.first)")
r_diag "store: $chunks0 chunks, now $over overlapping"
r_must "the store now holds overlapping chunks ($over)" [ "$over" -ge 2 ]
r_must "a broker starts on the damaged store" r_start_broker one
r_check "it says it repaired the store" grep -q "overlapping result chunks" "$R_DIR/one-broker.log"
st=$(r_wait "$id" 60)
r_check "the study is done again after its analysis is redone ($st)" [ "$st" = done ]
r_check "its rows are served, not an internal error" r_rows "$id" "$R_DIR/after.csv"
r_check "identical to before the damage (first outcome of each row kept)" \
    r_same "$R_DIR/before.csv" "$R_DIR/after.csv"
r_check "300 rows counted ($(r_field "$id" rows_done))" [ "$(r_field "$id" rows_done)" = 300 ]
over=$(sqlite3 "$db" "SELECT count(*) FROM results r WHERE study=$id AND EXISTS (SELECT 1
    FROM results p WHERE p.study=r.study AND p.first<r.first AND p.first+p.n>r.first)")
r_check "no overlapping chunk left ($over)" [ "$over" = 0 ]
r_check "tables available" r_quiet r_client results "$id"
r_stop "$R_BROKER_PID"
[ "$R_FAILED" -eq 0 ]
