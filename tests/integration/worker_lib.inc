# worker_lib.inc - shell helpers for the worker_*.sh and client_*.sh tests
# (sourced, not run): TAP output, a temp dir removed on exit, a broker on
# free loopback ports (ZeroMQ wildcard ports + --endpoints-file) and worker
# hosts, every process started here stopped by the EXIT trap.
# Needs TSIMOA_BIN (scripts/run-tests sets it).

: "${TSIMOA_BIN:?set TSIMOA_BIN to the directory of the built programs}"
: "${TSIMOA_MODE:=short}"
T_N=0
T_FAILED=0
T_PIDS=""
T_DIR=$(mktemp -d "${TMPDIR:-/tmp}/tsimoa-it.XXXXXX")

t_ok() { T_N=$((T_N + 1)); echo "ok $T_N - $*"; }
t_fail() { T_N=$((T_N + 1)); T_FAILED=$((T_FAILED + 1)); echo "not ok $T_N - $*"; }
# t_check DESCRIPTION COMMAND...: ok if the command succeeds
t_check() {
    _td=$1; shift
    if "$@"; then t_ok "$_td"; else t_fail "$_td"; fi
}
t_diag() { echo "# $*"; }
# t_same A B: A is not empty and B has the same bytes (two outputs that both
# came out empty, say from a command that failed twice, are not "the same")
t_same() { [ -s "$1" ] && cmp -s "$1" "$2"; }
# t_eq A B: A is not empty and B is the same text
t_eq() { [ -n "$1" ] && [ "$1" = "$2" ]; }

# T_KEEP=1 keeps the scratch directory T_DIR (to look at after a failure).
t_cleanup() {
    for _tp in $T_PIDS; do kill -TERM "$_tp" 2>/dev/null; done
    for _tp in $T_PIDS; do
        _ti=0
        while kill -0 "$_tp" 2>/dev/null && [ $_ti -lt 100 ]; do sleep 0.1; _ti=$((_ti + 1)); done
        kill -KILL "$_tp" 2>/dev/null
    done
    if [ "$T_FAILED" -gt 0 ]; then
        for f in "$T_DIR"/*.log; do
            [ -f "$f" ] || continue
            echo "# --- $(basename "$f") (last lines)"
            tail -n 15 "$f" | sed 's/^/# /'
        done
    fi
    [ -n "${T_KEEP:-}" ] || rm -rf "$T_DIR"
}
trap t_cleanup EXIT
trap 'exit 130' INT TERM

# t_start_broker NAME [ARGS...]: start a broker with a fresh store in
# T_DIR/NAME.db on free loopback ports; sets T_CLIENTS, T_WORKERS, T_BROKER_PID.
t_start_broker() {
    _tname=$1; shift
    rm -f "$T_DIR/$_tname.endpoints"
    "$TSIMOA_BIN/tsimoa-broker" --clients 'tcp://127.0.0.1:*' --workers 'tcp://127.0.0.1:*' \
        --db "$T_DIR/$_tname.db" --endpoints-file "$T_DIR/$_tname.endpoints" "$@" \
        >>"$T_DIR/$_tname-broker.log" 2>&1 &
    T_BROKER_PID=$!
    T_PIDS="$T_PIDS $T_BROKER_PID"
    _ti=0
    while [ ! -s "$T_DIR/$_tname.endpoints" ] && [ $_ti -lt 6000 ]; do
        kill -0 "$T_BROKER_PID" 2>/dev/null || break
        sleep 0.05; _ti=$((_ti + 1))
    done
    T_CLIENTS=$(sed -n 's/^clients=//p' "$T_DIR/$_tname.endpoints" 2>/dev/null)
    T_WORKERS=$(sed -n 's/^workers=//p' "$T_DIR/$_tname.endpoints" 2>/dev/null)
    [ -n "$T_CLIENTS" ] && [ -n "$T_WORKERS" ]
}

# t_start_workers NAME N [ARGS...]: a worker host with N children; sets T_WORKER_PID.
t_start_workers() {
    _tname=$1; _tn=$2; shift 2
    "$TSIMOA_BIN/tsimoa-worker" --broker "$T_WORKERS" -n "$_tn" "$@" >>"$T_DIR/$_tname-worker.log" 2>&1 &
    T_WORKER_PID=$!
    T_PIDS="$T_PIDS $T_WORKER_PID"
}

# t_stop PID: SIGTERM, wait up to 120 s (a sanitizer build's exit on a
# loaded machine takes seconds); returns the exit status (or 124).
t_stop() {
    kill -TERM "$1" 2>/dev/null
    _ti=0
    while kill -0 "$1" 2>/dev/null && [ $_ti -lt 1200 ]; do sleep 0.1; _ti=$((_ti + 1)); done
    if kill -0 "$1" 2>/dev/null; then kill -KILL "$1"; wait "$1" 2>/dev/null; return 124; fi
    wait "$1" 2>/dev/null
}

# the client against the current broker
t_client() { "$TSIMOA_BIN/tsimoa" --broker "$T_CLIENTS" --timeout 10000 "$@"; }

# t_submit FILE: submit and print the id
t_submit() { t_client --json submit "$1" | sed -n 's/.*"study":[[:space:]]*"\([0-9]*\)".*/\1/p'; }

# t_wait ID: wait until the study ends (status --watch, plain lines)
t_wait() { t_client status "$1" --watch >"$T_DIR/watch-$1.log" 2>&1; }

# t_rows_sorted ID FILE: the study's rows as CSV without the header, sorted
t_rows_sorted() { t_client results "$1" --csv | tail -n +2 | sort -t, -k1,1n >"$2"; }

t_done() {
    [ "$T_N" -gt 0 ] || t_fail "no test ran"
    echo "1..$T_N"
    [ "$T_FAILED" -eq 0 ]
}

# t_children PID: the pids of PID's children, one a line, ascending (from /proc)
t_children() {
    for _ts in /proc/[0-9]*/stat; do
        { read -r _tpid _ _ _tppid _ <"$_ts"; } 2>/dev/null || continue
        [ "$_tppid" = "$1" ] && echo "$_tpid"
    done | sort -n
}

# t_wait_children PID N: wait up to 60 s until PID has N children
t_wait_children() {
    _ti=0
    while [ "$(t_children "$1" | wc -l)" -ne "$2" ] && [ $_ti -lt 600 ]; do sleep 0.1; _ti=$((_ti + 1)); done
    [ "$(t_children "$1" | wc -l)" -eq "$2" ]
}

# t_listen NAME MODE: a plain TCP listener (python3) on a free loopback
# port, for a peer that is not a tsimoa broker: it holds every connection
# and never speaks (MODE hold, as a web server waiting for its request line
# does), closes it at once (close), or writes an error line and closes it
# (answer); its port in T_DIR/NAME.port, its pid in T_PIDS
t_listen() {
    python3 -c '
import os, socket, sys
s = socket.socket()
s.bind(("127.0.0.1", 0))
s.listen(16)
open(sys.argv[1] + ".tmp", "w").write(str(s.getsockname()[1]))
os.rename(sys.argv[1] + ".tmp", sys.argv[1])
held = []
while True:
    c = s.accept()[0]
    if sys.argv[2] == "hold":
        held.append(c)
        continue
    if sys.argv[2] == "answer":
        try:
            c.sendall(b"HTTP/1.1 400 Bad Request\r\n\r\n")
        except OSError:
            pass
    c.close()
' "$T_DIR/$1.port" "$2" &
    T_PIDS="$T_PIDS $!"
    _w=0
    while [ ! -s "$T_DIR/$1.port" ] && [ $_w -lt 600 ]; do sleep 0.05; _w=$((_w + 1)); done
}

# t_spec_mc FILE NAME SAMPLES SEED [DT]: a LifeSat Monte Carlo study of the
# Table 4.7 dispersions (Sec. 4.3); DT < 1 makes each flight slower.
t_spec_mc() {
    cat >"$1" <<SPEC
{
  "name": "$2",
  "kind": "mc",
  "model": "lifesat",
  "nominal": { "velocity": 9946.5, "longitude": -106.65, "latitude": 44.2, "altitude": 121920,
               "flight_path": -5.88, "azimuth": 180, "mass": 1560, "density": 1.2, "drag": 0.6679,
               "integrator": "paper", "dt": ${5:-1} },
  "frame": "spherical",
  "factors": [
    { "name": "density", "dist": "normal", "three_sigma_pct": 30 },
    { "name": "mass", "dist": "uniform", "tolerance_pct": 5 },
    { "name": "drag", "dist": "normal", "three_sigma_pct": 5 },
    { "name": "velocity", "dist": "normal", "three_sigma_pct": 2 },
    { "name": "flight_path", "dist": "normal", "three_sigma_pct": 0.75 },
    { "name": "altitude", "dist": "normal", "sigma": 250 },
    { "name": "latitude", "dist": "normal", "sigma": 0.05 },
    { "name": "azimuth", "dist": "normal", "three_sigma_pct": 1 },
    { "name": "longitude", "dist": "normal", "sigma": 0.1 }
  ],
  "design": { "samples": $3, "seed": $4 },
  "responses": ["latitude", "longitude", "peak_accel", "peak_dynamic_pressure"]
}
SPEC
}

# t_spec_l27 FILE NAME: the Sec. 4.3 L27 study with its ANOVA of latitude
t_spec_l27() {
    cat >"$1" <<SPEC
{
  "name": "$2",
  "kind": "oa",
  "model": "lifesat",
  "nominal": { "velocity": 9946.5, "longitude": -106.65, "latitude": 44.2, "altitude": 121920,
               "flight_path": -5.88, "azimuth": 180, "mass": 1560, "density": 1.2, "drag": 0.6679,
               "integrator": "paper" },
  "frame": "spherical",
  "factors": [
    { "name": "density", "dist": "normal", "three_sigma_pct": 30 },
    { "name": "mass", "dist": "uniform", "tolerance_pct": 5 },
    { "name": "drag", "dist": "normal", "three_sigma_pct": 5 },
    { "name": "velocity", "dist": "normal", "three_sigma_pct": 2 },
    { "name": "flight_path", "dist": "normal", "three_sigma_pct": 0.75 },
    { "name": "altitude", "dist": "normal", "sigma": 250 },
    { "name": "latitude", "dist": "normal", "sigma": 0.05 },
    { "name": "azimuth", "dist": "normal", "three_sigma_pct": 1 },
    { "name": "longitude", "dist": "normal", "sigma": 0.1 }
  ],
  "design": { "array": "L27", "columns": [1, 2, 3, 4, 5, 6, 7, 8, 9] },
  "responses": ["latitude", "longitude", "peak_accel", "peak_dynamic_pressure"],
  "analysis": { "anova": { "response": "latitude", "pool": ["azimuth", "longitude"] } }
}
SPEC
}

# t_field ID FIELD: a number from `status ID --json` (rows_done, rows_total, ...)
t_field() {
    t_client --json status "$1" | sed -n "s/.*\"$2\":[[:space:]]*\\([0-9.e+-]*\\).*/\\1/p" | head -n 1
}
# t_state ID: the study's state word
t_state() {
    t_client --json status "$1" | sed -n 's/.*"state":[[:space:]]*"\([a-z]*\)".*/\1/p' | head -n 1
}

# t_need VALUE WHAT: stop the test here (one failure) if VALUE is empty,
# so one refused submit does not cascade into a page of failures
t_need() {
    [ -n "$1" ] && return 0
    t_fail "$2"
    t_done
    exit 1
}
