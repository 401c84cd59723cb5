#!/bin/sh
# store_fsize.sh - the broker runs under a file size limit (ulimit -f,
# RLIMIT_FSIZE; LimitFSIZE= in a systemd unit) that the store reaches. A
# write past it must fail as a full disk's does, not kill the broker with
# SIGXFSZ (which it did, without a word): at start the broker exits 1
# saying so and naming the fix; mid-study the study is failed with the
# reason and the fix, the broker keeps answering, the rows stored before
# are served unchanged, and after a restart without the limit nothing
# stored is lost. The limit is the shell's ulimit on the broker alone (a
# wrapper that sets it and execs the broker).
. "$(dirname "$0")/worker_lib.inc"

# TSIMOA_BIN with a broker that runs under ulimit -f $T_DIR/fsize (KiB)
mkdir "$T_DIR/lim"
cat >"$T_DIR/lim/tsimoa-broker" <<WRAP
#!/bin/sh
ulimit -f "\$(cat "$T_DIR/fsize")" || exit 99
exec "$TSIMOA_BIN/tsimoa-broker" "\$@"
WRAP
chmod +x "$T_DIR/lim/tsimoa-broker"
ln -s "$TSIMOA_BIN/tsimoa" "$TSIMOA_BIN/tsimoa-worker" "$T_DIR/lim/"
BIN=$TSIMOA_BIN
s_ping() { t_client ping >/dev/null; }

# at start: a new store cannot be set up within 64 KiB
echo 64 >"$T_DIR/fsize"
TSIMOA_BIN=$T_DIR/lim
t_start_broker small
TSIMOA_BIN=$BIN
wait "$T_BROKER_PID"; rc=$?
t_check "a broker whose store cannot be set up within the limit exits 1 (exit $rc)" test "$rc" -eq 1
t_check "saying the file size limit is why, and the fix ($(tail -n 1 "$T_DIR/small-broker.log" | head -c 300))" \
    grep -q "cannot set up the store $T_DIR/small.db: .*file size limit (RLIMIT_FSIZE: ulimit -f.*raise it" \
    "$T_DIR/small-broker.log"

# a study stored without the limit
t_spec_mc "$T_DIR/a.json" before 3000 7
t_check "broker starts on free ports" t_start_broker f
t_need "$T_CLIENTS" "the broker starts"
cl=$T_CLIENTS; wk=$T_WORKERS
t_start_workers f 2
a=$(t_submit "$T_DIR/a.json")
t_need "$a" "the first study is accepted"
t_check "the first study completes" t_wait "$a"
t_client results "$a" --csv >"$T_DIR/a-before.csv"
t_check "its 3000 rows are served" test "$(wc -l <"$T_DIR/a-before.csv")" -eq 3001
t_stop "$T_BROKER_PID"

# 1 MiB: the store (about 0.6 MB) starts; a 100 000-row study (7.2 MB of
# outputs) cannot be stored
echo 1024 >"$T_DIR/fsize"
TSIMOA_BIN=$T_DIR/lim
t_start_broker f --clients "$cl" --workers "$wk"
TSIMOA_BIN=$BIN
t_need "$T_CLIENTS" "the broker restarts under the limit"
t_spec_mc "$T_DIR/b.json" big 100000 8
b=$(t_submit "$T_DIR/b.json")
t_need "$b" "the big study is accepted"
t_wait "$b"
t_check "the broker is alive after the limit was reached" kill -0 "$T_BROKER_PID"
t_check "it answers a ping" s_ping
t_check "the big study failed ($(t_state "$b"))" test "$(t_state "$b")" = failed
t_client status "$b" >"$T_DIR/b.status" 2>&1
t_check "with the reason and the fix ($(head -c 400 "$T_DIR/b.status"))" \
    grep -q "file size limit (RLIMIT_FSIZE: ulimit -f.*raise it" "$T_DIR/b.status"
t_client results "$a" --csv >"$T_DIR/a-during.csv"
t_check "the first study's rows are served unchanged" t_same "$T_DIR/a-before.csv" "$T_DIR/a-during.csv"
t_stop "$T_BROKER_PID"

# without the limit: nothing stored is lost
t_start_broker f --clients "$cl" --workers "$wk"
t_need "$T_CLIENTS" "the broker restarts without the limit"
t_client results "$a" --csv >"$T_DIR/a-after.csv"
t_check "after a restart the first study's rows are unchanged" t_same "$T_DIR/a-before.csv" "$T_DIR/a-after.csv"
t_check "the store passes integrity_check" \
    test "$(sqlite3 "$T_DIR/f.db" 'PRAGMA integrity_check' 2>&1 | head -n 1)" = ok
t_stop "$T_BROKER_PID"
t_done
