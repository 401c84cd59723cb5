#!/bin/sh
# daemon_options.sh - the command lines of tsimoa-broker and tsimoa-worker:
# an option without its value (at the end, or before another option), a
# --set without '=', a refused value, and --config given twice or naming
# a file that is missing or unreadable each stop the program with exit 2
# and a message naming the option and the fix, before any socket, store
# or child; a long --set value is taken whole. Nothing here keeps
# running: each program exits at its arguments.
. "$(dirname "$0")/worker_lib.inc"

# run PROG ARGS...: rc and $T_DIR/err (timeout: a program that starts
# instead of refusing fails here instead of hanging the suite)
run() {
    timeout 20 "$TSIMOA_BIN/$@" >"$T_DIR/out" 2>"$T_DIR/err"
    rc=$?
}
# refuse WHAT TEXT PROG ARGS...: exit 2 and TEXT in the message
refuse() {
    what=$1 text=$2
    shift 2
    run "$@"
    t_check "$what: exit 2 (got $rc), '$text' ($(head -c 200 "$T_DIR/err"))" \
        sh -c "[ $rc -eq 2 ] && grep -qF -- \"\$1\" '$T_DIR/err'" sh "$text"
}

# --set as the last argument: it takes KEY=VALUE (the broker said
# 'unknown argument "--set"')
refuse "tsimoa-broker --set at the end" "--set takes KEY=VALUE" tsimoa-broker --set
refuse "tsimoa-worker --set at the end" "--set takes KEY=VALUE" tsimoa-worker --set

# an option whose value is forgotten before another option: named as
# such (the broker took '--clients' as the store and refused the endpoint
# as an unknown argument; the worker's -n said it got '--broker')
refuse "tsimoa-broker --db --clients ..." \
    "--db takes a value, but the next argument is the option --clients (give the value after --db" \
    tsimoa-broker --db --clients 'tcp://127.0.0.1:*'
refuse "tsimoa-broker --config --db ..." \
    "--config takes a file (e.g. --config conf/broker.conf), but the next argument is the option --db" \
    tsimoa-broker --config --db "$T_DIR/x.db"
refuse "tsimoa-worker -n --broker ..." \
    "-n takes a value, but the next argument is the option --broker (give the value after -n" \
    tsimoa-worker -n --broker tcp://127.0.0.1:5556
refuse "tsimoa-worker --set -n 2" "--set takes KEY=VALUE (e.g. --set liveness=3), but the next argument is the option -n" \
    tsimoa-worker --set -n 2
refuse "tsimoa-broker --set without '='" "--set takes KEY=VALUE (e.g. --set heartbeat_ms=500) (got 'hwm')" \
    tsimoa-broker --set hwm

# --help and --version to a full disk: exit 2 and say so (they exited 0
# with nothing written)
if [ -w /dev/full ]; then
    for prog in tsimoa-broker tsimoa-worker; do
        for opt in --help --version; do
            "$TSIMOA_BIN/$prog" $opt >/dev/full 2>"$T_DIR/err"
            rc=$?
            t_check "$prog $opt to a full disk: exit 2 (got $rc), saying so ($(cat "$T_DIR/err"))" \
                sh -c "[ $rc -eq 2 ] && grep -q '$prog: writing the output' '$T_DIR/err'"
        done
        "$TSIMOA_BIN/$prog" --help >"$T_DIR/out" 2>"$T_DIR/err"
        rc=$?
        t_check "$prog --help to a file: exit 0 (got $rc) with its usage" \
            sh -c "[ $rc -eq 0 ] && grep -q '^usage: $prog' '$T_DIR/out'"
    done
else
    t_ok "--help and --version to a full disk # SKIP no writable /dev/full"
fi

# a long --set value is taken whole: the broker cut it at 1023 bytes
# without a word (the model path it warns about shows it), the worker
# refused one of 512 bytes or more as not KEY=VALUE
long=$(printf '%1100s' '' | tr ' ' a)
run tsimoa-broker --set "model_path=/nonexistent/$long/end" --db "$T_DIR/no/such/x.db" \
    --clients 'tcp://127.0.0.1:*' --workers 'tcp://127.0.0.1:*'
t_check "tsimoa-broker --set model_path= of 1116 bytes: taken whole (exit $rc; the warning names .../end)" \
    grep -q "$long/end does not exist" "$T_DIR/err"
refuse "tsimoa-worker --set model_path= of 1116 bytes: taken whole (the next --set is the one refused)" \
    "unknown key 'colour'" tsimoa-worker --set "model_path=/nonexistent/$long/end" --set colour=red

# a value refused on the command line: the message starts with the
# option (the worker named only the key: 'children takes ...' for -n 0)
refuse "tsimoa-worker -n 0" "tsimoa-worker: -n: children takes a whole number from 1 to 256 (got '0')" \
    tsimoa-worker -n 0
refuse "tsimoa-worker --broker 127.0.0.1:5556" "tsimoa-worker: --broker: broker takes a ZeroMQ endpoint" \
    tsimoa-worker --broker 127.0.0.1:5556
refuse "tsimoa-worker --set liveness=0" "tsimoa-worker: --set: liveness takes a whole number from 1 to 100" \
    tsimoa-worker --set liveness=0
refuse "tsimoa-broker --set liveness=0" "tsimoa-broker: --set: liveness takes an integer in 1..1000" \
    tsimoa-broker --set liveness=0
refuse "tsimoa-broker --clients ''" "tsimoa-broker: clients (--clients) must be a ZeroMQ endpoint" \
    tsimoa-broker --clients ''

# a configuration that is missing, or that this user may not read: the
# message names the file and what to check (it said 'give --config FILE'
# to one who had)
for prog in tsimoa-broker tsimoa-worker; do
    refuse "$prog --config of a missing file" \
        "cannot read the configuration $T_DIR/none.conf: No such file or directory (check the file --config names)" \
        $prog --config "$T_DIR/none.conf"
done
printf 'hwm = 20\n' >"$T_DIR/root.conf"
chmod 600 "$T_DIR/root.conf"
chmod 755 "$T_DIR"
if [ "$(id -u)" = 0 ] && command -v setpriv >/dev/null 2>&1; then
    setpriv --reuid=65534 --regid=65534 --clear-groups "$TSIMOA_BIN/tsimoa-worker" \
        --config "$T_DIR/root.conf" >"$T_DIR/out" 2>"$T_DIR/err"
    rc=$?
    t_check "a configuration this user may not read: exit 2 (got $rc), saying so ($(cat "$T_DIR/err"))" \
        sh -c "[ $rc -eq 2 ] && grep -q 'Permission denied (check the file --config names, and that this user may read it)' '$T_DIR/err'"
else
    t_ok "a configuration this user may not read # SKIP needs root and setpriv to be another user"
fi

# --config twice: one file only (the worker read the second and ignored
# the first, the broker let the second override the first's keys)
printf 'heartbeat_ms = 500\n' >"$T_DIR/a.conf"
printf 'heartbeat_ms = 700\n' >"$T_DIR/b.conf"
chmod 600 "$T_DIR/a.conf" "$T_DIR/b.conf"
for prog in tsimoa-broker tsimoa-worker; do
    refuse "$prog --config given twice" \
        "--config is given twice ($T_DIR/a.conf, then $T_DIR/b.conf): give one file" \
        $prog --config "$T_DIR/a.conf" --config "$T_DIR/b.conf" --set liveness=0
done

t_done
