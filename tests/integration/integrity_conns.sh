#!/bin/sh
# integrity_conns.sh - idle or hostile connections cannot take the broker's
# descriptors, and local administration always gets in:
#  1. started with the usual soft limit of 1024 descriptors, the broker
#     raises it to the hard limit (the systemd unit sets LimitNOFILE), so
#     with 1500 idle client connections open a new client is still answered
#     (before, accept() failed with EMFILE and later clients got no answer);
#  2. with max_client_connections = 20 and 20 idle connections held, the
#     21st and later are closed at once with a log line naming the endpoint
#     and the cap, a new client gets no answer there, and the admin endpoint
#     (ipc://STORE.admin) answers `ping` and `status`; once the idle peers
#     leave, clients are answered again; max_worker_connections the same way
#     on the workers endpoint;
#  3. under a hard descriptor limit of 200, the default caps come from the
#     limit (60 per endpoint), 150 idle connections do not exhaust it, and
#     the admin endpoint answers `status` meanwhile.
. tests/integration/reliability_lib.inc
r_need_server
rogue=$R_TOOLS/rogue
[ -x "$rogue" ] || r_skip_all "tests/tools/rogue not built"
hard=$(ulimit -H -n)
[ "$hard" = unlimited ] && hard=1048576

# r_wait_log FILE PATTERN: wait (up to 60 s) until the broker's log has it
r_wait_log() {
    _i=0
    until grep -q -- "$2" "$1" || [ $_i -ge 600 ]; do sleep 0.1; _i=$((_i + 1)); done
    grep -q -- "$2" "$1"
}
# r_idle EP COUNT NAME: COUNT idle connections to EP held until killed; sets IDLE_PID
r_idle() {
    "$rogue" idle --endpoint "$1" --count "$2" --seconds 600 >"$R_DIR/$3.out" 2>&1 &
    IDLE_PID=$!
    R_PIDS="$R_PIDS $IDLE_PID"
    _i=0
    until grep -q opened "$R_DIR/$3.out" || [ $_i -ge 600 ]; do sleep 0.1; _i=$((_i + 1)); done
    r_diag "$3: $(cat "$R_DIR/$3.out")"
}
# the broker's socket descriptors
r_sockets() { ls -l /proc/"$1"/fd 2>/dev/null | grep -c 'socket:'; }
r_admin_of() { sed -n 's/^admin=//p' "$R_DIR/$1.endpoints"; }

# r_broker_lim NAME SOFT:HARD [ARGS...]: a broker under that descriptor
# limit (prlimit); sets R_BROKER_PID, R_CLIENTS, R_WORKERS
r_broker_lim() {
    _n=$1 _l=$2; shift 2
    prlimit --nofile="$_l" "$TSIMOA_BIN/tsimoa-broker" --clients 'tcp://127.0.0.1:*' \
        --workers 'tcp://127.0.0.1:*' --db "$R_DIR/$_n.db" --endpoints-file "$R_DIR/$_n.endpoints" \
        "$@" >"$R_DIR/$_n-broker.log" 2>&1 &
    R_BROKER_PID=$!
    R_PIDS="$R_PIDS $R_BROKER_PID"
    _i=0
    while [ ! -s "$R_DIR/$_n.endpoints" ] && kill -0 $R_BROKER_PID 2>/dev/null && [ $_i -lt 600 ]; do
        sleep 0.1; _i=$((_i + 1))
    done
    R_CLIENTS=$(sed -n 's/^clients=//p' "$R_DIR/$_n.endpoints" 2>/dev/null)
    R_WORKERS=$(sed -n 's/^workers=//p' "$R_DIR/$_n.endpoints" 2>/dev/null)
    [ -n "$R_CLIENTS" ]
}

# ---- 1. the descriptor limit is raised --------------------------------
nconn=1500
if [ "$hard" -lt 4096 ]; then
    r_skip "the hard descriptor limit ($hard) is too low to show the raise"
else
    r_must "broker starts with a soft limit of 1024 descriptors" r_broker_lim raise "1024:$hard"
    r_check "it raises its limit" grep -q "descriptors: limit raised from 1024 to $hard" "$R_DIR/raise-broker.log"
    r_idle "$R_CLIENTS" "$nconn" idle-raise
    # wait until the broker holds the descriptors
    i=0
    while [ "$(r_sockets "$R_BROKER_PID")" -lt "$nconn" ] && [ $i -lt 600 ]; do
        sleep 0.1; i=$((i + 1))
    done
    fds=$(r_sockets "$R_BROKER_PID")
    r_check "the broker holds the $nconn idle connections ($fds sockets)" [ "$fds" -ge "$nconn" ]
    got=0
    for k in 1 2 3; do r_client ping >/dev/null 2>&1 && got=$((got + 1)); done
    r_check "a new client is answered ($got of 3 pings)" [ "$got" -eq 3 ]
    kill "$IDLE_PID" 2>/dev/null
    r_stop "$R_BROKER_PID"
fi

# ---- 2. explicit caps, the admin endpoint ------------------------------
r_must "broker starts with max_client_connections 20, max_worker_connections 2" \
    r_start_broker caps --set max_client_connections=20 --set max_worker_connections=2
log=$R_DIR/caps-broker.log
admin=$(r_admin_of caps)
r_must "the endpoints file names the admin endpoint ($admin)" [ -n "$admin" ]
private() { [ "$admin" = "ipc://$R_DIR/caps.db.admin" ] && [ "$(stat -c %a "$R_DIR/caps.db.admin")" = 600 ]; }
r_check "the admin socket is the store's (STORE.admin), mode 0600" private
r_spec "$R_DIR/small.json" small 20 7
id=$(r_submit "$R_DIR/small.json")
r_must "a study is submitted ($id)" [ -n "$id" ]
r_idle "$R_CLIENTS" 25 idle-caps
r_check "the 21st connection is refused with a log line naming the endpoint and the cap" \
    r_wait_log "$log" "clients endpoint $R_CLIENTS is full: 20 connections (max_client_connections 20)"
grep 'endpoint.*is full' "$log" | head -n 2 | sed 's/^/# /'
R_TIMEOUT=3000 r_client ping >"$R_DIR/full-ping.out" 2>&1
rc=$?
sed 's/^/# /' "$R_DIR/full-ping.out"
r_check "a new client gets no answer on the full clients endpoint (exit $rc)" [ "$rc" -eq 3 ]
r_check "and is told the endpoint may be full, and of the admin endpoint" \
    grep -q "closed it again, [0-9]* times.*may be full.*admin endpoint" "$R_DIR/full-ping.out"
r_check "the admin endpoint answers ping" "$TSIMOA_BIN/tsimoa" --broker "$admin" --timeout 10000 ping
"$TSIMOA_BIN/tsimoa" --broker "$admin" --timeout 10000 status "$id" >"$R_DIR/admin-status.out" 2>&1
rc=$?
sed 's/^/# /' "$R_DIR/admin-status.out"
r_check "the admin endpoint answers status $id (exit $rc)" grep -q "study $id" "$R_DIR/admin-status.out"
kill "$IDLE_PID" 2>/dev/null
wait "$IDLE_PID" 2>/dev/null
r_check "the endpoint logs that it has room again" r_wait_log "$log" "clients endpoint $R_CLIENTS has room again"
got=0; i=0
while [ $got -eq 0 ] && [ $i -lt 20 ]; do
    R_TIMEOUT=3000 r_client ping >/dev/null 2>&1 && got=1; i=$((i + 1))
done
r_check "clients are answered again once the idle peers left" [ "$got" -eq 1 ]
r_idle "$R_WORKERS" 4 idle-workers
r_check "the workers endpoint caps its connections too, and says so" \
    r_wait_log "$log" "workers endpoint $R_WORKERS is full: 2 connections (max_worker_connections 2)"
kill "$IDLE_PID" 2>/dev/null
r_stop "$R_BROKER_PID"

# ---- 3. caps derived from a low descriptor limit -----------------------
r_must "a broker starts under a hard limit of 200 descriptors" r_broker_lim low 200:200
low=$R_BROKER_PID
admin=$(r_admin_of low)
log=$R_DIR/low-broker.log
r_check "its caps come from the limit: (200 - 64 kept - 16 admin) / 2 = 60 per endpoint" \
    grep -q "connections: descriptor limit 200; clients at most 60, workers at most 60" "$log"
r_idle "$R_CLIENTS" 150 idle-low
r_check "150 idle connections fill the clients endpoint, with a log line" \
    r_wait_log "$log" "clients endpoint $R_CLIENTS is full: 60 connections (max_client_connections 60)"
"$TSIMOA_BIN/tsimoa" --broker "$admin" --timeout 10000 list >"$R_DIR/low-list.out" 2>&1
rc=$?
r_check "the admin endpoint answers meanwhile (list, exit $rc)" [ "$rc" -eq 0 ]
fds=$(ls /proc/$low/fd 2>/dev/null | wc -l)
r_diag "broker descriptors open: $fds of 200; $(grep -c 'more connections closed' "$log") count lines"
r_check "the broker holds fewer descriptors than its limit ($fds < 200)" [ "$fds" -lt 200 ]
kill "$IDLE_PID" 2>/dev/null
r_stop $low
[ "$R_FAILED" -eq 0 ]
