#!/bin/sh
# store_zeroed.sh - a power cut that left a result file its length but not
# its bytes (zeros where two chunks were, as some file systems leave a file
# whose size reached the disk before its data): the file's synced mark
# (DB.rows/ID.synced, the end of the bytes the checkpointer had synced) is
# set back to before the first of them, as the last checkpoint before the
# cut would have left it. The restarted broker reads back the chunks past
# the mark, drops the two whose bytes do not match their check, flies
# their rows again, and the study ends done with every row identical bit
# for bit to before. Zeros below the mark are not a power cut's: they are
# refused when read (results, analyze-study), naming the rows and the
# file, never handed on as numbers, and the fix, which, followed (the file
# cut back to the damaged chunk), has those rows flown again.
. "$(dirname "$0")/worker_lib.inc"

spec="$T_DIR/mc.json"
t_spec_mc "$spec" zeroed 3000 7
t_check "broker starts on free ports" t_start_broker z --set max_rows_per_job=200 --set first_rows_per_job=100 --set min_rows_per_job=50
t_need "$T_CLIENTS" "the broker starts"
cl=$T_CLIENTS; wk=$T_WORKERS
t_start_workers z 2
id=$(t_submit "$spec")
t_need "$id" "the study is accepted"
t_check "the study completes" t_wait "$id"
t_check "it is done" test "$(t_state "$id")" = done
t_client results "$id" --csv >"$T_DIR/before.csv"
t_check "its rows are exported ($(wc -l <"$T_DIR/before.csv") lines)" \
    test "$(wc -l <"$T_DIR/before.csv")" -eq 3001
t_stop "$T_BROKER_PID"
t_check "a clean stop marks the file synced to its end" \
    t_eq "$(cat "$T_DIR/z.db.rows/$id.synced")" "$(stat -c %s "$T_DIR/z.db.rows/$id")"

dbq() { sqlite3 -separator " " "$T_DIR/z.db" "$1"; }
nchunks=$(dbq "select count(*) from results where study=$id")
t_check "the study is in several chunks ($nchunks)" test "$nchunks" -ge 6
# the third chunk from the end and the last one (offset, bytes, rows)
set -- $(dbq "select off, bytes, first, n from results where study=$id order by off desc limit 1 offset 2")
off1=$1; len1=$2; first1=$3; n1=$4
set -- $(dbq "select off, bytes, first, n from results where study=$id order by off desc limit 1")
off2=$1; len2=$2; first2=$3; n2=$4
zero() { dd if=/dev/zero of="$T_DIR/z.db.rows/$id" bs=1 seek="$1" count="$2" conv=notrunc 2>/dev/null; }
zero "$off1" "$len1"
zero "$off2" "$len2"
printf '%s\n' "$off1" >"$T_DIR/z.db.rows/$id.synced"
t_diag "zeroed rows $first1..$((first1 + n1 - 1)) and $first2..$((first2 + n2 - 1)); mark $off1"

t_start_broker z --clients "$cl" --workers "$wk" --set max_rows_per_job=200 --set first_rows_per_job=100 --set min_rows_per_job=50
t_need "$T_CLIENTS" "the broker restarts on the same store"
t_check "it reads back the three chunks past the mark" \
    grep -q "store: 3 result chunks (0.0[0-9] MB) written after their files were last synced were read back" \
    "$T_DIR/z-broker.log"
t_check "it drops the two zeroed chunks at start, saying why" \
    grep -q "store: 2 result chunks whose bytes were missing from their files or did not match their check" \
    "$T_DIR/z-broker.log"
t_check "the study resumes from the rows kept" \
    grep -q "study $id .* resumed: $((3000 - n1 - n2)) of 3000 rows stored" "$T_DIR/z-broker.log"
t_check "the study completes again" t_wait "$id"
t_check "it is done" test "$(t_state "$id")" = done
t_client results "$id" --csv >"$T_DIR/after.csv"
t_check "its rows equal the rows before the damage, bit for bit" t_same "$T_DIR/before.csv" "$T_DIR/after.csv"
t_check "every row is stored once" \
    test "$(dbq "select sum(n), count(distinct first), min(first), max(first + n) from results where study=$id")" = \
    "3000 $(dbq "select count(*) from results where study=$id") 0 3000"
t_stop "$T_BROKER_PID"
t_check "the clean stop marks the file to its new end" \
    t_eq "$(cat "$T_DIR/z.db.rows/$id.synced")" "$(stat -c %s "$T_DIR/z.db.rows/$id")"

# zeros below the mark: kept at start, refused when read
set -- $(dbq "select off, bytes, first, n from results where study=$id order by off limit 1")
zero "$1" "$2"
t_start_broker z --clients "$cl" --workers "$wk"
t_need "$T_CLIENTS" "the broker restarts again"
t_check "nothing is read back or dropped at start" \
    test "$(grep -c 'were read back\|were dropped' "$T_DIR/z-broker.log")" = 2
t_check "the study stays done" test "$(t_state "$id")" = done
t_client results "$id" --csv >"$T_DIR/bad.csv" 2>"$T_DIR/bad.err"; rc=$?
t_check "reading its rows fails (exit $rc)" test "$rc" -ne 0
t_check "naming the damaged rows ($(head -c 300 "$T_DIR/bad.err"))" \
    grep -q "rows $3..$(($3 + $4 - 1)) of study $id are damaged" "$T_DIR/bad.err"
t_client analyze-study "$id" >"$T_DIR/an.out" 2>&1; rc=$?
t_check "analyze-study fails too (exit $rc)" test "$rc" -ne 0
t_check "naming the damaged rows and the file, not only that a read failed ($(head -c 300 "$T_DIR/an.out"))" \
    grep -q "rows $3..$(($3 + $4 - 1)) of study $id are damaged: their bytes in $T_DIR/z.db.rows/$id" "$T_DIR/an.out"
t_check "and the fix: cut the file back to the damaged chunk" \
    grep -q "stop the broker, truncate -s $1 that file and start it" "$T_DIR/bad.err"
# the fix followed: the rows from the damaged chunk on are flown again
t_stop "$T_BROKER_PID"
truncate -s "$1" "$T_DIR/z.db.rows/$id"
t_start_broker z --clients "$cl" --workers "$wk"
t_need "$T_CLIENTS" "the broker restarts on the file cut back"
t_check "the study completes once more" t_wait "$id"
t_check "it is done" test "$(t_state "$id")" = done
t_client results "$id" --csv >"$T_DIR/fixed.csv"
t_check "its rows equal the rows before any damage, bit for bit" t_same "$T_DIR/before.csv" "$T_DIR/fixed.csv"
t_done
