#!/bin/sh
# store_backup.sh - the backup and restore of docs/SERVER.md ("Backing up
# the store"), its commands as written there: a backup taken while a study
# is being flown (the broker writing), one taken with the broker stopped,
# one of the finished study; each restored into a fresh directory, a
# broker started on it; the partial ones fly the rows they lack and every
# restore ends with `results ID --csv` identical bit for bit to the
# original store's. The database restored alone (without its PATH.rows)
# is refused.
. "$(dirname "$0")/worker_lib.inc"

spec="$T_DIR/mc.json"
total=4000
t_spec_mc "$spec" backup "$total" 11
bargs="--set max_rows_per_job=200 --set first_rows_per_job=100 --set min_rows_per_job=50"
t_check "broker starts on free ports" t_start_broker live $bargs
t_need "$T_CLIENTS" "the broker starts"
cl=$T_CLIENTS; wk=$T_WORKERS
# throttled: 2 children of 4000 us a row fly at most 500 rows a second, so
# the study lasts 8 s or more and both backups below come mid-study
t_start_workers live 2 --set row_delay_us=4000
wpid=$T_WORKER_PID
id=$(t_submit "$spec")
t_need "$id" "the study is accepted"

db=$T_DIR/live.db
stored() { sqlite3 "$db" "select coalesce(sum(n), 0) from results where study=$id"; }
_i=0
while [ "$(stored)" -lt 300 ] && [ $_i -lt 3000 ]; do sleep 0.1; _i=$((_i + 1)); done
t_check "some rows are stored ($(stored) of $total)" test "$(stored)" -ge 300

# the commands of docs/SERVER.md, taken from the page as written: the
# backup's four lines (after the line setting DB and BK) and the
# restore's copy
page=$(dirname "$0")/../../docs/SERVER.md
bk_cmds=$(sed -n '/^    DB=.* BK=/,/^$/p' "$page" | sed -n 's/^    \(umask\|sqlite3\|cp\|rm\) /\1 /p')
rs_cmds=$(sed -n 's/^    \(test ! -e "$DB" .*cp -a "$BK" "$DB" .*\)/\1/p' "$page")
t_check "docs/SERVER.md gives the backup's four commands" test "$(printf '%s\n' "$bk_cmds" | wc -l)" -eq 4
t_check "and the restore's copy" test -n "$rs_cmds"
t_diag "backup: $(printf '%s; ' "$bk_cmds")restore: $rs_cmds"
backup() { DB=$1 BK=$2 sh -ec "umask 022; $bk_cmds"; }   # DB BK
restore() { DB=$T_DIR/$2.db BK=$1 sh -ec "$rs_cmds"; }   # BK NAME: T_DIR/NAME.db
mkdir "$T_DIR/bk1" "$T_DIR/bk2" "$T_DIR/bk3"
t_check "a backup is taken while the study is flown" backup "$db" "$T_DIR/bk1/tsimoa.db"
b1=$(sqlite3 "$T_DIR/bk1/tsimoa.db" "select coalesce(sum(n), 0) from results where study=$id")
t_check "the live backup holds part of the study ($b1 of $total rows)" test "$b1" -lt "$total"
t_check "the copy of the database is as private as the store (0600, under umask 022)" \
    test "$(stat -c %a "$T_DIR/bk1/tsimoa.db")" = 600
t_check "the backup passes SQLite's integrity check" \
    test "$(sqlite3 "$T_DIR/bk1/tsimoa.db" 'PRAGMA integrity_check')" = ok

# the broker stopped mid-study: the same commands, and a plain copy
t_stop "$wpid"
t_check "the broker stops cleanly" t_stop "$T_BROKER_PID"
b2=$(stored)
t_check "the stopped store holds part of the study ($b2 of $total)" test "$b2" -lt "$total"
t_check "a backup is taken with the broker stopped" backup "$db" "$T_DIR/bk2/tsimoa.db"

t_start_broker live --clients "$cl" --workers "$wk" $bargs
t_need "$T_CLIENTS" "the broker restarts on the store"
t_start_workers live 2
wpid=$T_WORKER_PID
t_check "the study completes" t_wait "$id"
t_check "it is done" test "$(t_state "$id")" = done
t_client results "$id" --csv >"$T_DIR/ref.csv"
t_check "its rows are exported ($(wc -l <"$T_DIR/ref.csv") lines)" \
    test "$(wc -l <"$T_DIR/ref.csv")" -eq $((total + 1))
t_check "a backup of the finished study is taken, the broker running" \
    backup "$db" "$T_DIR/bk3/tsimoa.db"
t_stop "$wpid"
t_stop "$T_BROKER_PID"

# restore: each backup into a fresh directory, a broker on it
for b in 1 2 3; do
    t_check "backup $b is restored into a fresh place" restore "$T_DIR/bk$b/tsimoa.db" r$b
    t_start_broker r$b $bargs
    t_need "$T_CLIENTS" "a broker starts on restored backup $b"
    if [ "$(t_state "$id")" != done ]; then
        t_start_workers r$b 2
        t_check "restore $b: the study completes" t_wait "$id"
    fi
    t_check "restore $b: the study is done" test "$(t_state "$id")" = done
    t_client results "$id" --csv >"$T_DIR/r$b.csv"
    t_check "restore $b: results --csv is identical to the original's, bit for bit" \
        t_same "$T_DIR/ref.csv" "$T_DIR/r$b.csv"
    [ -n "${T_WORKER_PID:-}" ] && t_stop "$T_WORKER_PID"
    T_WORKER_PID=
    t_check "restore $b: the broker stops cleanly" t_stop "$T_BROKER_PID"
done

# the database alone is no backup: refused at start, naming the directory
mkdir "$T_DIR/alone"
sqlite3 "$db" "VACUUM INTO '$T_DIR/alone/tsimoa.db'"
timeout 60 "$TSIMOA_BIN/tsimoa-broker" --clients 'tcp://127.0.0.1:*' --workers 'tcp://127.0.0.1:*' \
    --db "$T_DIR/alone/tsimoa.db" >"$T_DIR/alone.log" 2>&1; rc=$?
t_check "a database restored without its PATH.rows is refused (exit $rc)" test "$rc" -ne 0
t_check "naming the missing directory ($(head -c 200 "$T_DIR/alone.log"))" \
    grep -q "alone/tsimoa.db.rows" "$T_DIR/alone.log"
t_done
