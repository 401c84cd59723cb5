#!/bin/sh
# client_unreachable.sh - a broker that is not there: every server command
# gives a clear message after --timeout and exits 3; bad arguments exit 2.
. "$(dirname "$0")/worker_lib.inc"

# a loopback port nobody listens on (port 1, tcpmux, is never served here)
nobody=tcp://127.0.0.1:1
for cmd in "ping" "list" "status 1" "results 1" "cancel 1"; do
    # shellcheck disable=SC2086
    "$TSIMOA_BIN/tsimoa" --broker "$nobody" --timeout 300 $cmd >"$T_DIR/out" 2>"$T_DIR/err"
    rc=$?
    if [ $rc -eq 3 ] && grep -q "did not answer within 300 ms" "$T_DIR/err"; then
        t_ok "'$cmd' without a broker exits 3 with the message"
    else
        t_fail "'$cmd' without a broker: exit $rc, stderr: $(cat "$T_DIR/err")"
    fi
done
"$TSIMOA_BIN/tsimoa" --broker "$nobody" --timeout 300 submit conf/studies/nominal.json 2>"$T_DIR/err"
rc=$?
t_check "submit without a broker exits 3 (got $rc)" [ $rc -eq 3 ]
t_check "the message names the endpoint and the fix" grep -q "tcp://127.0.0.1:1.*--broker" "$T_DIR/err"
echo '{"name": "x"}' >"$T_DIR/s.json"
"$TSIMOA_BIN/tsimoa" --broker "$nobody" --timeout 300 submit "$T_DIR/s.json" 2>"$T_DIR/err"
rc=$?
t_check "a bad spec without a broker exits 2, checked before any network (got $rc)" [ $rc -eq 2 ]
t_check "... naming the file" grep -q "s.json: " "$T_DIR/err"
sed 's/"samples": 1000/"samples": -5/' conf/studies/sec41_mc1.json >"$T_DIR/neg.json"
"$TSIMOA_BIN/tsimoa" --broker "$nobody" --timeout 300 submit "$T_DIR/neg.json" 2>"$T_DIR/err"
rc=$?
t_check "a bad field exits 2 (got $rc)" [ $rc -eq 2 ]
t_check "... naming the file and the field ($(cat "$T_DIR/err"))" grep -q "neg.json: design.samples" "$T_DIR/err"

"$TSIMOA_BIN/tsimoa" --broker tcp://127.0.0.1:99999 --timeout 300 ping 2>"$T_DIR/err"
rc=$?
t_check "a port past 65535 exits 2 (got $rc), not a ping of its low 16 bits (:34463)" [ $rc -eq 2 ]
t_check "... naming the endpoint and the range" grep -q "tcp://127.0.0.1:99999.*1 to 65535" "$T_DIR/err"
# an IPv6 address without its ']': libzmq would take it, and the ping would
# time out as if no broker ran there
"$TSIMOA_BIN/tsimoa" --broker 'tcp://[::1:5555' --timeout 300 ping 2>"$T_DIR/err"
rc=$?
t_check "tcp://[::1:5555 exits 2 (got $rc), not a timeout" [ $rc -eq 2 ]
t_check "... naming the endpoint and the fix ($(cat "$T_DIR/err"))" \
    sh -c "grep -qF \"'tcp://[::1:5555': the IPv6 address has no closing ']'\" '$T_DIR/err' &&
           grep -qF 'tcp://[::1]:PORT' '$T_DIR/err'"
"$TSIMOA_BIN/tsimoa" --broker 'tcp://::1:5555' --timeout 300 ping 2>"$T_DIR/err"
rc=$?
t_check "tcp://::1:5555 (no brackets) exits 2 (got $rc), not a timeout" [ $rc -eq 2 ]
t_check "... naming the endpoint and the fix ($(cat "$T_DIR/err"))" \
    sh -c "grep -qF \"'tcp://::1:5555': an IPv6 address not in brackets\" '$T_DIR/err' &&
           grep -qF 'tcp://[::1]:PORT' '$T_DIR/err'"
"$TSIMOA_BIN/tsimoa" --broker "$nobody" status x7 2>"$T_DIR/err"
rc=$?
t_check "a malformed id exits 2 (got $rc)" [ $rc -eq 2 ]
echo '{"name": ' >"$T_DIR/bad.json"
"$TSIMOA_BIN/tsimoa" --broker "$nobody" submit "$T_DIR/bad.json" 2>"$T_DIR/err"
rc=$?
t_check "a malformed study file exits 2 before any network (got $rc)" [ $rc -eq 2 ]
t_check "the message says where" grep -q "line" "$T_DIR/err"
"$TSIMOA_BIN/tsimoa" --broker "$nobody" submit "$T_DIR" 2>"$T_DIR/err"
rc=$?
t_check "a directory given as the study file exits 2, saying so (got $rc)" \
    sh -c "[ $rc -eq 2 ] && grep -q 'Is a directory (give the study.s JSON file)' '$T_DIR/err'"
"$TSIMOA_BIN/tsimoa" --broker "$nobody" plot 1 --footprint 2>"$T_DIR/err"
rc=$?
t_check "plot without -o exits 2 (got $rc)" [ $rc -eq 2 ]
"$TSIMOA_BIN/tsimoa" --broker 2>"$T_DIR/err"
rc=$?
t_check "--broker without its endpoint exits 2 and says so (rc $rc: $(cat "$T_DIR/err"))" \
    sh -c "[ $rc -eq 2 ] && grep -q -- '--broker needs a value' '$T_DIR/err'"
"$TSIMOA_BIN/tsimoa" --timeout 2>"$T_DIR/err"
rc=$?
t_check "--timeout without its value exits 2 and says so (rc $rc)" \
    sh -c "[ $rc -eq 2 ] && grep -q -- '--timeout needs a value' '$T_DIR/err'"
# something that is not a tsimoa broker listens there: a plain TCP listener
# that takes connections and never speaks (as a web server waiting for a
# request line does): named as such, not as a broker that did not answer
t_listen plain hold
"$TSIMOA_BIN/tsimoa" --broker "tcp://127.0.0.1:$(cat "$T_DIR/plain.port")" --timeout 500 ping \
    >"$T_DIR/out" 2>"$T_DIR/err"
rc=$?
t_diag "a plain TCP listener: exit $rc: $(cat "$T_DIR/err")"
t_check "a peer that is not a ZeroMQ broker: exit 3, named as not a tsimoa broker" \
    sh -c "[ $rc -eq 3 ] && grep -q 'no ZeroMQ handshake completed.*not a tsimoa broker.*--broker' '$T_DIR/err'"
t_check "... and, with a --timeout under the default, that it may be too short" \
    grep -q 'or --timeout 500 is too short for it (the default is 5000)' "$T_DIR/err"
"$TSIMOA_BIN/tsimoa" --broker "tcp://127.0.0.1:$(cat "$T_DIR/plain.port")" --timeout 6000 ping \
    >"$T_DIR/out" 2>"$T_DIR/err"
t_check "... which a --timeout over the default does not say ($(cat "$T_DIR/err"))" \
    sh -c "grep -q 'no ZeroMQ handshake completed' '$T_DIR/err' && ! grep -q 'too short' '$T_DIR/err'"
# a listener that takes each connection and hangs up at once (as a
# program that answers with an error line and closes): it looks as a full
# broker does, and the message names both
t_listen hangup answer
"$TSIMOA_BIN/tsimoa" --broker "tcp://127.0.0.1:$(cat "$T_DIR/hangup.port")" --timeout 3000 ping \
    >"$T_DIR/out" 2>"$T_DIR/err"
rc=$?
t_diag "a listener that hangs up: exit $rc: $(cat "$T_DIR/err")"
t_check "a peer that hangs up: exit 3, named as a full broker or not a tsimoa broker" \
    sh -c "[ $rc -eq 3 ] && grep -q 'closed it again.*may be full.*otherwise it is not a tsimoa broker: check --broker' '$T_DIR/err'"
"$TSIMOA_BIN/tsimoa" status --help >"$T_DIR/out"
rc=$?
t_check "status --help exits 0 on stdout" [ $rc -eq 0 -a -s "$T_DIR/out" ]
t_done
