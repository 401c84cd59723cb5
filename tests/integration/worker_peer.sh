#!/bin/sh
# worker_peer.sh - a worker pointed at something that is not a tsimoa
# broker says which, once it has waited a liveness period (the test waits
# for the warning that names the cause: on a loaded machine the socket's
# first event may come after the first warning): nothing listens
# at the endpoint (a closed port), or the peer took the connection but no
# ZeroMQ handshake came (a plain TCP listener, as a web server waiting for
# its request line; a stopped broker); a broker that handshook and then
# fell silent keeps the plain message.
. "$(dirname "$0")/worker_lib.inc"

# t_wait_line FILE PATTERN: wait (bounded) until FILE has a line matching PATTERN
t_wait_line() {
    _wi=0
    until grep -q "$2" "$1" 2>/dev/null || [ $_wi -ge 1200 ]; do sleep 0.05; _wi=$((_wi + 1)); done
    grep -q "$2" "$1" 2>/dev/null
}

t_listen plain hold
plain="tcp://127.0.0.1:$(cat "$T_DIR/plain.port")"
t_check "the plain listener is up ($plain)" [ -s "$T_DIR/plain.port" ]
"$TSIMOA_BIN/tsimoa-worker" --broker "$plain" --set heartbeat_ms=250 >"$T_DIR/plain-worker.log" 2>&1 &
wp=$!
T_PIDS="$T_PIDS $wp"
t_wait_line "$T_DIR/plain-worker.log" "no word from the broker.*took the connection"
line=$(grep -m1 "no word from the broker.*took the connection" "$T_DIR/plain-worker.log")
t_diag "plain listener: $line"
t_check "a plain TCP listener is named as not a tsimoa broker, with the fix" \
    sh -c "printf '%s\n' \"\$1\" | grep -qF '$plain took the connection but is not a tsimoa broker (no ZeroMQ handshake)' &&
           printf '%s\n' \"\$1\" | grep -q 'check --broker.*reconnecting in [0-9]* ms'" - "$line"
t_check "... never as a port where nothing listens" \
    sh -c "! grep -q 'nothing listens' '$T_DIR/plain-worker.log'"
t_stop "$wp"
t_check "the worker stops with status 0 (got $?)" [ $? -eq 0 ]

# a listener that hangs up at once
t_listen hangup close
hangup="tcp://127.0.0.1:$(cat "$T_DIR/hangup.port")"
"$TSIMOA_BIN/tsimoa-worker" --broker "$hangup" --set heartbeat_ms=250 >"$T_DIR/hangup-worker.log" 2>&1 &
wh=$!
T_PIDS="$T_PIDS $wh"
t_wait_line "$T_DIR/hangup-worker.log" "no word from the broker.*closed it before"
line=$(grep -m1 "no word from the broker.*closed it before" "$T_DIR/hangup-worker.log")
t_diag "a listener that hangs up: $line"
t_check "a listener that hangs up: closed before the ZeroMQ handshake, not a tsimoa broker" \
    sh -c "printf '%s\n' \"\$1\" | grep -q '$hangup took the connection and closed it before the ZeroMQ handshake completed, [0-9]* times: it is not a tsimoa broker.*check --broker'" - "$line"
t_stop "$wh"

# a loopback port nobody listens on (port 1, tcpmux, is never served here)
nobody=tcp://127.0.0.1:1
"$TSIMOA_BIN/tsimoa-worker" --broker "$nobody" --set heartbeat_ms=250 >"$T_DIR/nobody-worker.log" 2>&1 &
wn=$!
T_PIDS="$T_PIDS $wn"
t_wait_line "$T_DIR/nobody-worker.log" "no word from the broker.*nothing listens"
line=$(grep -m1 "no word from the broker.*nothing listens" "$T_DIR/nobody-worker.log")
t_diag "closed port: $line"
t_check "a closed port: nothing listens there, with the fix" \
    sh -c "printf '%s\n' \"\$1\" | grep -qF 'nothing listens at $nobody (the connection was refused): check --broker'" - "$line"
t_check "... never a peer that took the connection" \
    sh -c "! grep -q 'took the connection' '$T_DIR/nobody-worker.log'"
t_stop "$wn"

# a real broker: connected and handshook, then stopped (SIGSTOP): the first
# warning is the plain one (the handshake worked); the reconnection reaches
# only the stopped process's listen queue and is named as such
t_start_broker st --set heartbeat_ms=100
t_check "the broker is up" [ -n "$T_CLIENTS" ]
t_start_workers st 1 --set heartbeat_ms=100
i=0
until t_client ping 2>/dev/null | grep -q ' 1 worker'; do
    i=$((i + 1)); [ $i -lt 600 ] || break; sleep 0.1
done
t_check "the worker connected" [ $i -lt 600 ]
kill -STOP "$T_BROKER_PID"
t_wait_line "$T_DIR/st-worker.log" "no word from the broker"
line=$(grep -m1 "no word from the broker" "$T_DIR/st-worker.log")
t_diag "silent broker: $line"
t_check "a broker that handshook and fell silent: the plain message" \
    sh -c "printf '%s\n' \"\$1\" | grep -q 'no word from the broker at $T_WORKERS for [0-9]* ms: reconnecting in [0-9]* ms\$'" - "$line"
t_wait_line "$T_DIR/st-worker.log" "is not a tsimoa broker"
t_diag "stopped broker, reconnected: $(grep -m1 'is not a tsimoa broker' "$T_DIR/st-worker.log")"
t_check "the reconnection to the stopped broker: no handshake, stopped or hung named" \
    grep -q "took the connection but is not a tsimoa broker (no ZeroMQ handshake), or the broker there is stopped or hung" \
    "$T_DIR/st-worker.log"
kill -CONT "$T_BROKER_PID"
i=0
until t_client ping 2>/dev/null | grep -q ' 1 worker'; do
    i=$((i + 1)); [ $i -lt 600 ] || break; sleep 0.1
done
t_check "the worker is back once the broker resumes" [ $i -lt 600 ]
t_stop "$T_WORKER_PID"
t_check "the worker host stops with status 0 (got $?)" [ $? -eq 0 ]
t_done
