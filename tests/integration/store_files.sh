#!/bin/sh
# store_files.sh - the broker's files and configuration: the store and its
# -wal and -shm files, and the endpoints file, are created 0600 (0640 and
# the group with store_group), an older world-readable store is tightened;
# a store on a directory the broker cannot write says so, and result files
# on a read-only mount say so and the fix, a store that is
# a FIFO or a directory is refused untouched, an endpoints file that is a
# directory is refused naming the option; a study whose
# stored tables cannot be read says so and exits non-zero (its rows are
# still served); a configuration that is a directory or a FIFO (at once,
# not waiting for a writer), that group or others may change, or that
# gives a key twice is refused by the broker and the worker with exit 2.
. "$(dirname "$0")/worker_lib.inc"
umask 022
mode() { stat -c %a "$1" 2>/dev/null; }

# a fresh store: 0600 whatever the umask
t_start_broker m
t_start_workers m 1
t_spec_l27 "$T_DIR/l27.json" it-files
id=$(t_submit "$T_DIR/l27.json")
t_need "$id" "the L27 study is accepted"
t_wait "$id"
t_check "the store is 0600 with umask 022 (got $(mode "$T_DIR/m.db"))" [ "$(mode "$T_DIR/m.db")" = 600 ]
t_check "its -wal file too (got $(mode "$T_DIR/m.db-wal"))" [ "$(mode "$T_DIR/m.db-wal")" = 600 ]
t_check "its -shm file too (got $(mode "$T_DIR/m.db-shm"))" [ "$(mode "$T_DIR/m.db-shm")" = 600 ]
t_check "the endpoints file too (got $(mode "$T_DIR/m.endpoints"))" [ "$(mode "$T_DIR/m.endpoints")" = 600 ]
t_stop "$T_WORKER_PID"
t_stop "$T_BROKER_PID"

# the stored tables damaged: results says so and exits non-zero; the rows
# are still served
sqlite3 "$T_DIR/m.db" "UPDATE analyses SET tables = '{\"damaged' WHERE study = $id"
t_start_broker m
t_client results "$id" >"$T_DIR/out" 2>"$T_DIR/err"
rc=$?
t_check "results of a study whose tables cannot be read exits non-zero (got $rc)" [ $rc -ne 0 ]
t_check "... and says they cannot be read, not that it has not finished" \
    sh -c "grep -q 'stored tables of study $id cannot be read' '$T_DIR/err' &&
           ! grep -q 'has not finished' '$T_DIR/out' '$T_DIR/err'"
t_client results "$id" --csv >"$T_DIR/csv" 2>"$T_DIR/err"
rc=$?
t_check "its rows are still served with --csv (exit $rc, $(($(wc -l <"$T_DIR/csv") - 1)) rows)" \
    [ $rc -eq 0 -a "$(wc -l <"$T_DIR/csv")" -eq 28 ]
t_stop "$T_BROKER_PID"

# store_group: 0640 and the group
t_start_broker g --set store_group=daemon
t_check "with store_group: the store is 0640 (got $(mode "$T_DIR/g.db"))" [ "$(mode "$T_DIR/g.db")" = 640 ]
t_check "... of that group (got $(stat -c %G "$T_DIR/g.db"))" [ "$(stat -c %G "$T_DIR/g.db")" = daemon ]
t_check "... the endpoints file too ($(mode "$T_DIR/g.endpoints") $(stat -c %G "$T_DIR/g.endpoints"))" \
    [ "$(mode "$T_DIR/g.endpoints") $(stat -c %G "$T_DIR/g.endpoints")" = "640 daemon" ]
t_stop "$T_BROKER_PID"
timeout 60 "$TSIMOA_BIN/tsimoa-broker" --db "$T_DIR/x.db" --set store_group=no-such-group-here \
    --clients 'tcp://127.0.0.1:*' --workers 'tcp://127.0.0.1:*' >"$T_DIR/err" 2>&1
t_check "an unknown store_group is refused with its name" grep -q "no group 'no-such-group-here'" "$T_DIR/err"

# an older store others could read is tightened
sqlite3 "$T_DIR/old.db" "PRAGMA journal_mode=WAL; CREATE TABLE t(x);" >/dev/null
chmod 644 "$T_DIR/old.db"
t_start_broker old --db "$T_DIR/old.db"
t_check "an existing 0644 store is made 0600 (got $(mode "$T_DIR/old.db"))" [ "$(mode "$T_DIR/old.db")" = 600 ]
t_stop "$T_BROKER_PID"

# a store on a directory the broker cannot write (a read-only mount: root
# writes any directory otherwise)
ro=$T_DIR/ro
mkdir -p "$ro"
if unshare -m sh -c "mount -t tmpfs -o size=1m tmpfs '$ro' && mount -o remount,ro '$ro'" 2>/dev/null; then
    unshare -m sh -c "mount -t tmpfs -o size=1m tmpfs '$ro' && mount -o remount,ro '$ro' &&
        exec timeout 60 '$TSIMOA_BIN/tsimoa-broker' --db '$ro/t.db' --clients 'tcp://127.0.0.1:*' \
        --workers 'tcp://127.0.0.1:*'" >"$T_DIR/ro.err" 2>&1
    rc=$?
    t_check "a store on a read-only directory: exit 1 (got $rc)" [ $rc -eq 1 ]
    t_check "... saying the directory is not writable ($(tail -n 1 "$T_DIR/ro.err" | cut -c 1-140))" \
        sh -c "grep -q \"store's directory $ro is not writable\" '$T_DIR/ro.err' &&
               ! grep -q 'not a usable tsimoa store' '$T_DIR/ro.err'"
    # the store's directory writable, its result files' directory not
    mkdir -p "$T_DIR/rw/t.db.rows"
    unshare -m sh -c "mount --bind '$T_DIR/rw/t.db.rows' '$T_DIR/rw/t.db.rows' &&
        mount -o remount,bind,ro '$T_DIR/rw/t.db.rows' &&
        exec timeout 60 '$TSIMOA_BIN/tsimoa-broker' --db '$T_DIR/rw/t.db' --clients 'tcp://127.0.0.1:*' \
        --workers 'tcp://127.0.0.1:*'" >"$T_DIR/rorows.err" 2>&1
    rc=$?
    t_check "result files on a read-only mount: exit 1 (got $rc)" [ $rc -eq 1 ]
    t_check "... naming the directory and the fix ($(tail -n 1 "$T_DIR/rorows.err" | cut -c 1-160))" \
        grep -q "cannot set the mode of $T_DIR/rw/t.db.rows to 0700: Read-only file system (the broker sets the mode of the store's files and writes them: run it as their owner, on a file system mounted read-write, or give another --db)" "$T_DIR/rorows.err"
else
    t_ok "read-only store directory # SKIP mount namespaces not permitted here"
    t_ok "read-only store directory message # SKIP"
    t_ok "result files on a read-only mount # SKIP mount namespaces not permitted here"
    t_ok "result files on a read-only mount message # SKIP"
fi

# a --db that is not a file: refused, and left as it was (the broker used
# to set its mode to 0600: --db /dev/null as root broke /dev/null)
mkfifo -m 644 "$T_DIR/db.fifo"
mkdir -p "$T_DIR/db.dir"
for db in db.fifo db.dir; do
    timeout 20 "$TSIMOA_BIN/tsimoa-broker" --db "$T_DIR/$db" --clients 'tcp://127.0.0.1:*' \
        --workers 'tcp://127.0.0.1:*' >"$T_DIR/err" 2>&1
    rc=$?
    t_check "--db $db: exit 1 (got $rc), naming what it is ($(tail -n 1 "$T_DIR/err" | cut -c 1-120))" \
        sh -c "[ $rc -eq 1 ] && grep -q \"the store $T_DIR/$db is a .*: --db takes the store's file\" '$T_DIR/err'"
done
t_check "... the FIFO keeps its mode 0644 (got $(mode "$T_DIR/db.fifo")) and gets no lock file beside it" \
    sh -c "[ $(mode "$T_DIR/db.fifo") = 644 ] && [ ! -e '$T_DIR/db.fifo.lock' ]"

# an endpoints file that names a directory: the message names the option,
# and no ENDPOINTS.tmp is left behind (it was, and the message named only
# the path)
mkdir -p "$T_DIR/ep.dir"
timeout 20 "$TSIMOA_BIN/tsimoa-broker" --db "$T_DIR/ep.db" --clients 'tcp://127.0.0.1:*' \
    --workers 'tcp://127.0.0.1:*' --endpoints-file "$T_DIR/ep.dir" >"$T_DIR/err" 2>&1
rc=$?
t_check "--endpoints-file DIR: exit 1 (got $rc), naming the option ($(tail -n 1 "$T_DIR/err" | cut -c 1-150))" \
    sh -c "[ $rc -eq 1 ] && grep -q 'cannot write the endpoints file $T_DIR/ep.dir (--endpoints-file): Is a directory' '$T_DIR/err'"
t_check "... leaving no ep.dir.tmp" [ ! -e "$T_DIR/ep.dir.tmp" ]

# configuration files, broker and worker alike
mkdir -p "$T_DIR/confdir"
for prog in tsimoa-broker tsimoa-worker; do
    "$TSIMOA_BIN/$prog" --config "$T_DIR/confdir" >"$T_DIR/out" 2>"$T_DIR/err"
    rc=$?
    t_check "$prog --config DIR: exit 2 (got $rc), saying it is a directory" \
        sh -c "[ $rc -eq 2 ] && grep -q 'is a directory' '$T_DIR/err'"
    rm -f "$T_DIR/conf.fifo"
    mkfifo -m 600 "$T_DIR/conf.fifo"
    timeout 20 "$TSIMOA_BIN/$prog" --config "$T_DIR/conf.fifo" >"$T_DIR/out" 2>"$T_DIR/err"
    rc=$?
    t_check "$prog --config FIFO: exit 2 at once, not waiting for a writer (got $rc: $(cat "$T_DIR/err"))" \
        sh -c "[ $rc -eq 2 ] && grep -q 'conf.fifo is not a regular file (a FIFO)' '$T_DIR/err'"
    printf 'log_level = info\n' >"$T_DIR/gw.conf"
    chmod 664 "$T_DIR/gw.conf"
    "$TSIMOA_BIN/$prog" --config "$T_DIR/gw.conf" >"$T_DIR/out" 2>"$T_DIR/err"
    rc=$?
    t_check "$prog: a configuration group may change: exit 2 (got $rc), with the fix" \
        sh -c "[ $rc -eq 2 ] && grep -q 'chmod go-w' '$T_DIR/err'"
    printf 'heartbeat_ms = 1000\nlog_level = info\nheartbeat_ms = 500\n' >"$T_DIR/dup.conf"
    chmod 644 "$T_DIR/dup.conf"
    "$TSIMOA_BIN/$prog" --config "$T_DIR/dup.conf" >"$T_DIR/out" 2>"$T_DIR/err"
    rc=$?
    t_check "$prog: a key given twice: exit 2 (got $rc) naming both lines ($(cat "$T_DIR/err"))" \
        sh -c "[ $rc -eq 2 ] && grep -q 'dup.conf:3: heartbeat_ms is given twice (first on line 1)' '$T_DIR/err'"
done
t_done
