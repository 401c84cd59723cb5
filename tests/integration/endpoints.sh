#!/bin/sh
# endpoints.sh - the broker binds what an operator writes: IPv6 addresses
# (tcp://[::1]:*, with workers and clients connecting there too) and host
# names (tcp://localhost:*); a failure gives the real reason (a name that
# does not resolve, an address the host does not have, a port in use), not
# "No such device"; the warning for an endpoint reachable from other hosts
# says whether CURVE is on.
. "$(dirname "$0")/worker_lib.inc"

# broker_fails NAME ARGS...: a broker that must refuse to start; its
# message in T_DIR/NAME.err, exit status in rc
broker_fails() {
    _n=$1; shift
    timeout 60 "$TSIMOA_BIN/tsimoa-broker" --db "$T_DIR/$_n.db" "$@" >"$T_DIR/$_n.err" 2>&1
    rc=$?
}

if ip -6 addr show dev lo 2>/dev/null | grep -q '::1'; then
    t_start_broker v6 --clients 'tcp://[::1]:*' --workers 'tcp://[::1]:*'
    t_check "a broker binds tcp://[::1]:* ($(head -n 1 "$T_DIR/v6.endpoints" 2>/dev/null))" \
        sh -c "grep -q '^clients=tcp://\[::1\]:[0-9]' '$T_DIR/v6.endpoints'"
    t_start_workers v6 1
    t_spec_l27 "$T_DIR/l27.json" it-ipv6
    t_client submit "$T_DIR/l27.json" --wait >"$T_DIR/out" 2>&1
    rc=$?
    t_check "a worker and a client on [::1] fly a study (exit $rc)" [ $rc -eq 0 ]
    t_stop "$T_WORKER_PID"
    t_stop "$T_BROKER_PID"
else
    t_ok "IPv6 # SKIP no ::1 on this host's loopback"
    t_ok "IPv6 study # SKIP no ::1"
fi

t_start_broker name --clients 'tcp://localhost:*' --workers 'tcp://localhost:*'
t_check "a broker binds tcp://localhost:* (on $T_CLIENTS)" [ -n "$T_CLIENTS" ]
port=${T_CLIENTS##*:}
"$TSIMOA_BIN/tsimoa" --broker "tcp://localhost:$port" --timeout 10000 ping >"$T_DIR/out" 2>&1
t_check "a client reaches it as tcp://localhost:$port" grep -q "pong from" "$T_DIR/out"
t_check "the loopback name gives no warning about other hosts" \
    sh -c "! grep -q 'reachable from other hosts' '$T_DIR/name-broker.log'"
# the same port again: the real reason
broker_fails inuse --clients "$T_CLIENTS" --workers 'tcp://127.0.0.1:*'
t_check "a port in use: exit 1 (got $rc)" [ $rc -eq 1 ]
t_check "... saying the port is in use ($(tail -n 1 "$T_DIR/inuse.err" | cut -c 1-120))" \
    grep -q "port is in use (is another broker running" "$T_DIR/inuse.err"
t_stop "$T_BROKER_PID"

broker_fails noname --clients 'tcp://no-such-host.invalid:*' --workers 'tcp://127.0.0.1:*'
t_check "a host name that does not resolve: exit 1 (got $rc)" [ $rc -eq 1 ]
t_check "... says so, not 'No such device'" \
    sh -c "grep -q \"host name 'no-such-host.invalid' does not resolve\" '$T_DIR/noname.err' &&
           ! grep -q 'No such device' '$T_DIR/noname.err'"
broker_fails noaddr --clients 'tcp://192.0.2.1:*' --workers 'tcp://127.0.0.1:*'
t_check "an address this host does not have: exit 1 (got $rc)" [ $rc -eq 1 ]
t_check "... says so" grep -q "this host has no such address" "$T_DIR/noaddr.err"
broker_fails bad --clients 'tcp://127.0.0.1' --workers 'tcp://127.0.0.1:*'
t_check "an endpoint without a port: exit 1 (got $rc), saying so" \
    sh -c "[ $rc -eq 1 ] && grep -q 'no port' '$T_DIR/bad.err'"
# a port past 65535: libzmq would keep its low 16 bits (:99999 binds :34463)
broker_fails bigport --clients 'tcp://127.0.0.1:99999' --workers 'tcp://127.0.0.1:*'
t_check "a port past 65535: exit 1 (got $rc), naming the port and the range" \
    sh -c "[ $rc -eq 1 ] && grep -q \"port '99999' is not a number from 1 to 65535\" '$T_DIR/bigport.err'"
# an IPv6 address without its ']', or no host: named, with the fix (libzmq
# said only "No such device")
broker_fails v6open --clients 'tcp://[::1:*' --workers 'tcp://127.0.0.1:*'
t_check "tcp://[::1:* (no ']'): exit 1 (got $rc), naming the endpoint and the fix" \
    sh -c "[ $rc -eq 1 ] && grep -qF \"to tcp://[::1:*: the IPv6 address has no closing ']'\" '$T_DIR/v6open.err' &&
           grep -qF 'tcp://[::1]:PORT' '$T_DIR/v6open.err'"
broker_fails v6bare --clients 'tcp://::1:*' --workers 'tcp://127.0.0.1:*'
t_check "tcp://::1:* (no brackets): exit 1 (got $rc), naming the endpoint and the fix" \
    sh -c "[ $rc -eq 1 ] && grep -qF 'to tcp://::1:*: an IPv6 address not in brackets' '$T_DIR/v6bare.err' &&
           grep -qF 'tcp://[::1]:PORT' '$T_DIR/v6bare.err'"
broker_fails v6empty --clients 'tcp://127.0.0.1:*' --workers 'tcp://[]:*'
t_check "tcp://[]:*: exit 1 (got $rc), saying the brackets are empty" \
    sh -c "[ $rc -eq 1 ] && grep -q 'the brackets hold no address' '$T_DIR/v6empty.err'"
broker_fails nohost --clients 'tcp://:*' --workers 'tcp://127.0.0.1:*'
t_check "tcp://:* (no host): exit 1 (got $rc), saying so" \
    sh -c "[ $rc -eq 1 ] && grep -q \"no host before ':PORT'\" '$T_DIR/nohost.err'"
# the wildcard host still binds
t_start_broker star --workers 'tcp://*:*'
t_check "a broker binds tcp://*:* (on $T_WORKERS)" [ -n "$T_WORKERS" ]
t_stop "$T_BROKER_PID"

# reachable from other hosts: the warning says whether CURVE is on
t_start_broker open --clients 'tcp://127.0.0.1:*' --workers 'tcp://0.0.0.0:*'
t_check "0.0.0.0 without CURVE: the warning says CURVE is off" \
    grep -q "workers endpoint .* reachable from other hosts.*CURVE is off" "$T_DIR/open-broker.log"
t_stop "$T_BROKER_PID"
"$TSIMOA_BIN/tsimoa" keygen --dir "$T_DIR" broker >/dev/null 2>&1
"$TSIMOA_BIN/tsimoa" keygen --dir "$T_DIR" w1 >/dev/null 2>&1
t_start_broker closed --clients 'tcp://127.0.0.1:*' --workers 'tcp://0.0.0.0:*' \
    --set curve_secret_key="$T_DIR/broker.key" --set curve_allow_workers="$T_DIR/w1.pub"
t_check "0.0.0.0 with CURVE: the warning says CURVE is on" \
    grep -q "workers endpoint .* reachable from other hosts.*CURVE is on" "$T_DIR/closed-broker.log"
t_stop "$T_BROKER_PID"

# a relative --db: the store is made absolute, so the admin endpoint beside
# it, in the log and in the endpoints file, reaches it from any directory
mkdir -p "$T_DIR/rel"
(cd "$T_DIR/rel" && exec "$TSIMOA_BIN/tsimoa-broker" --db rel.db \
    --clients 'tcp://127.0.0.1:*' --workers 'tcp://127.0.0.1:*' \
    --endpoints-file "$T_DIR/rel.endpoints") >"$T_DIR/rel-broker.log" 2>&1 &
T_BROKER_PID=$!
T_PIDS="$T_PIDS $T_BROKER_PID"
_ti=0
while [ ! -s "$T_DIR/rel.endpoints" ] && [ $_ti -lt 6000 ]; do
    kill -0 "$T_BROKER_PID" 2>/dev/null || break
    sleep 0.05; _ti=$((_ti + 1))
done
adm=$(sed -n 's/^admin=//p' "$T_DIR/rel.endpoints" 2>/dev/null)
t_diag "a broker on --db rel.db: admin endpoint $adm"
t_check "with a relative --db the endpoints file names the admin endpoint by its absolute path" \
    [ "$adm" = "ipc://$T_DIR/rel/rel.db.admin" ]
(cd / && "$TSIMOA_BIN/tsimoa" --broker "$adm" --timeout 10000 ping) >"$T_DIR/out" 2>&1
rc=$?
t_check "and a client in another directory reaches it (exit $rc)" [ $rc -eq 0 ]
t_stop "$T_BROKER_PID"
t_done
