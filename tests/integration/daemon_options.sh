#!/bin/sh
# daemon_options.sh - the command lines of tsimoa-broker and tsimoa-worker:
# an option without its value, a --set too long or without '=', and an
# option that must come once given twice are refused with exit 2 and a
# message naming the option and the fix, before any socket, store or
# child. Nothing here keeps running: each program exits at its arguments.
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

t_done
