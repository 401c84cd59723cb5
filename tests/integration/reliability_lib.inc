# reliability_lib.inc - shell helpers for the fault_*.sh, hostile_*.sh and
# security tests (sourced, not run): TAP output, a temp dir removed on
# exit, brokers on loopback ports (ZeroMQ wildcard ports + --endpoints-file,
# or a fixed port for restarts on the same store), worker hosts, study specs
# and row comparison. Every process started here is stopped by the EXIT
# trap, by its own pid. Needs TSIMOA_BIN (scripts/run-tests sets it).

: "${TSIMOA_BIN:?set TSIMOA_BIN to the directory of the built programs}"
: "${TSIMOA_MODE:=short}"
R_N=0
R_FAILED=0
R_PIDS=""
R_DIR=$(mktemp -d "${TMPDIR:-/tmp}/tsimoa-rel.XXXXXX")
R_TOOLS=${TSIMOA_TOOLS:-$(cd "$TSIMOA_BIN/.." && pwd)/tests/tools}

r_ok() { R_N=$((R_N + 1)); echo "ok $R_N - $*"; }
r_fail() { R_N=$((R_N + 1)); R_FAILED=$((R_FAILED + 1)); echo "not ok $R_N - $*"; }
r_skip() { R_N=$((R_N + 1)); echo "ok $R_N # SKIP $*"; }
r_check() {
    d=$1; shift
    if "$@"; then r_ok "$d"; else r_fail "$d"; fi
}
r_diag() { echo "# $*"; }
# r_same A B: A is not empty and B has the same bytes (two outputs that both
# came out empty, say from a command that failed twice, are not "the same")
r_same() { [ -s "$1" ] && cmp -s "$1" "$2"; }
# r_must DESCRIPTION COMMAND...: like r_check, but the test stops on failure
# (nothing after it can be judged).
r_must() {
    d=$1; shift
    if "$@"; then r_ok "$d"; else r_fail "$d"; exit 1; fi
}
# r_skip_all REASON: the whole test cannot run here
r_skip_all() { r_skip "$*"; exit 0; }

r_cleanup() {
    for p in $R_PIDS; do kill -TERM "$p" 2>/dev/null; done
    for p in $R_PIDS; do
        i=0
        while kill -0 "$p" 2>/dev/null && [ $i -lt 50 ]; do sleep 0.1; i=$((i + 1)); done
        kill -KILL "$p" 2>/dev/null
    done
    if [ "$R_FAILED" -gt 0 ]; then
        for f in "$R_DIR"/*.log; do
            [ -f "$f" ] || continue
            echo "# --- $(basename "$f") (last lines)"
            tail -n 15 "$f" | sed 's/^/# /'
        done
    fi
    [ -n "${R_KEEP:-}" ] && { echo "# kept $R_DIR"; return; }
    rm -rf "$R_DIR"
}
trap r_cleanup EXIT
trap 'exit 130' INT TERM

# r_need_server: skip the test while the broker or worker is not built yet.
r_need_server() {
    "$TSIMOA_BIN/tsimoa-broker" --db "$R_DIR/probe.db" --clients 'tcp://127.0.0.1:*' \
        --workers 'tcp://127.0.0.1:*' --endpoints-file "$R_DIR/probe.ep" >"$R_DIR/probe.out" 2>&1 &
    pp=$!
    i=0
    while [ ! -s "$R_DIR/probe.ep" ] && kill -0 $pp 2>/dev/null && [ $i -lt 1200 ]; do
        sleep 0.05; i=$((i + 1))
    done
    if [ ! -s "$R_DIR/probe.ep" ]; then
        kill -KILL $pp 2>/dev/null; wait $pp 2>/dev/null
        r_skip_all "the broker does not run yet: $(head -n 1 "$R_DIR/probe.out")"
    fi
    kill -TERM $pp 2>/dev/null; wait $pp 2>/dev/null
    "$TSIMOA_BIN/tsimoa-worker" --help >/dev/null 2>&1 ||
        r_skip_all "the worker is not built yet"
}

# r_start_broker NAME [ARGS...]: a broker on the store R_DIR/NAME.db. The
# first start takes free ports; later starts of the same NAME (restarts
# after a crash) bind the same ports. Sets R_CLIENTS, R_WORKERS, R_BROKER_PID.
r_start_broker() {
    name=$1; shift
    ep=$R_DIR/$name.endpoints
    if [ -s "$ep.first" ]; then
        c=$(sed -n 's/^clients=//p' "$ep.first"); w=$(sed -n 's/^workers=//p' "$ep.first")
    else
        c='tcp://127.0.0.1:*'; w='tcp://127.0.0.1:*'
    fi
    rm -f "$ep"
    # R_BROKER_PRELOAD: a shim (tests/preload) loaded into the broker only
    ${R_BROKER_PRELOAD:+env LD_PRELOAD="$R_BROKER_PRELOAD" \
        ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}verify_asan_link_order=0"} \
        "$TSIMOA_BIN/tsimoa-broker" --clients "$c" --workers "$w" --db "$R_DIR/$name.db" \
        --endpoints-file "$ep" "$@" >>"$R_DIR/$name-broker.log" 2>&1 &
    R_BROKER_PID=$!
    R_PIDS="$R_PIDS $R_BROKER_PID"
    i=0
    while [ ! -s "$ep" ] && [ $i -lt 6000 ]; do
        kill -0 "$R_BROKER_PID" 2>/dev/null || break
        sleep 0.05; i=$((i + 1))
    done
    [ -s "$ep" ] || return 1
    [ -s "$ep.first" ] || cp "$ep" "$ep.first"
    R_CLIENTS=$(sed -n 's/^clients=//p' "$ep")
    R_WORKERS=$(sed -n 's/^workers=//p' "$ep")
    [ -n "$R_CLIENTS" ] && [ -n "$R_WORKERS" ]
}

# r_start_workers NAME N [ARGS...]: a worker host with N children; sets R_WORKER_PID.
r_start_workers() {
    name=$1; n=$2; shift 2
    "$TSIMOA_BIN/tsimoa-worker" --broker "$R_WORKERS" -n "$n" "$@" >>"$R_DIR/$name-worker.log" 2>&1 &
    R_WORKER_PID=$!
    R_PIDS="$R_PIDS $R_WORKER_PID"
}

# r_stop PID: SIGTERM, up to 120 s, then SIGKILL.
r_stop() {
    kill -TERM "$1" 2>/dev/null
    i=0
    while kill -0 "$1" 2>/dev/null && [ $i -lt 1200 ]; do sleep 0.1; i=$((i + 1)); done
    kill -KILL "$1" 2>/dev/null
    wait "$1" 2>/dev/null
}

r_client() { "$TSIMOA_BIN/tsimoa" --broker "$R_CLIENTS" --timeout "${R_TIMEOUT:-10000}" "$@"; }

# r_spec FILE NAME ROWS SEED [DT]: a LifeSat Monte Carlo study of ROWS rows
# (the Sec. 4.1 dispersions); DT (integrator step, s) sets the cost per row.
r_spec() {
    cat >"$1" <<SPEC
{
  "name": "$2",
  "kind": "mc",
  "model": "lifesat",
  "nominal": { "dt": ${5:-1} },
  "frame": "cartesian",
  "factors": [
    { "name": "pos_x", "dist": "normal", "sigma": 5000 },
    { "name": "pos_y", "dist": "normal", "sigma": 5000 },
    { "name": "pos_z", "dist": "normal", "sigma": 5000 },
    { "name": "mass", "dist": "uniform", "tolerance_pct": 5 },
    { "name": "density", "dist": "normal", "three_sigma_pct": 30 },
    { "name": "drag", "dist": "normal", "three_sigma_pct": 5 },
    { "name": "vel_x", "dist": "normal", "three_sigma_pct": 2 },
    { "name": "vel_y", "dist": "normal", "three_sigma_pct": 2 },
    { "name": "vel_z", "dist": "normal", "three_sigma_pct": 2 }
  ],
  "design": { "samples": $3, "seed": $4 },
  "responses": [ "latitude", "longitude" ]
}
SPEC
}

# r_submit SPEC: prints the new study's id.
r_submit() {
    r_client submit "$1" 2>>"$R_DIR/client.log" | sed -n 's/.* as study \([0-9][0-9]*\).*/\1/p' | head -n 1
}

# r_state ID: the study's state (queued, running, done, ...), "" if no answer.
r_state() {
    r_client --json status "$1" 2>/dev/null | tr -d ' \t\n' | sed -n 's/.*"state":"\([a-z]*\)".*/\1/p'
}
# r_message ID: the study's status message ("" if none or no answer).
r_message() {
    r_client --json status "$1" 2>/dev/null | tr -d '\t\n' | sed -n 's/.*"message": *"\([^"]*\)".*/\1/p'
}
# r_field ID FIELD: a numeric field of the study's status.
r_field() {
    r_client --json status "$1" 2>/dev/null | tr -d ' \t\n' | sed -n "s/.*\"$2\":\([0-9.e+-]*\).*/\1/p"
}

# r_wait ID SECONDS: wait until the study is done, failed or cancelled;
# prints the final state ("timeout" if it did not end).
r_wait() {
    t=0
    while [ "$t" -lt $(($2 * 10)) ]; do
        s=$(r_state "$1")
        case "$s" in done | failed | cancelled) echo "$s"; return 0 ;; esac
        sleep 0.1; t=$((t + 1))
    done
    echo timeout
    return 1
}

# r_rows ID FILE: the study's rows as CSV, sorted by row number (header
# first); also those a failed or cancelled study kept (results exits 1).
r_rows() {
    r_client results "$1" --csv >"$2.raw" 2>>"$R_DIR/client.log"
    _rc=$?
    [ "$_rc" -eq 0 ] || [ "$_rc" -eq 1 ] || return 1
    { head -n 1 "$2.raw"; tail -n +2 "$2.raw" | sort -t, -k1,1n; } >"$2"
}

# r_row_stats FILE: prints "rows N distinct N duplicates N" of a CSV from r_rows.
r_row_stats() {
    n=$(tail -n +2 "$1" | wc -l)
    d=$(tail -n +2 "$1" | cut -d, -f1 | sort -u | wc -l)
    echo "rows $n distinct $d duplicates $((n - d))"
}

# r_rss PID: resident memory in kB (VmRSS of /proc/PID/status), 0 if gone.
r_rss() { sed -n 's/^VmRSS:[[:space:]]*\([0-9]*\).*/\1/p' "/proc/$1/status" 2>/dev/null || echo 0; }

# r_integrity DB: "ok" if PRAGMA integrity_check passes.
r_integrity() { sqlite3 "$1" 'PRAGMA integrity_check;' 2>&1 | head -n 1; }

# r_children PID: the pids of PID's child processes.
r_children() { pgrep -P "$1" 2>/dev/null; }

# r_reference NAME SPEC SECONDS: run SPEC undisturbed on its own broker and
# two workers; leaves the rows in R_DIR/NAME.csv. 0 if it completed.
r_reference() {
    r_start_broker "$1" || return 1
    bp=$R_BROKER_PID
    r_start_workers "$1" 2
    wp=$R_WORKER_PID
    id=$(r_submit "$2")
    [ -n "$id" ] || { r_stop $wp; r_stop $bp; return 1; }
    st=$(r_wait "$id" "$3")
    r_rows "$id" "$R_DIR/$1.csv"
    r_stop $wp
    r_stop $bp
    r_diag "undisturbed run: $st, $(r_status_counts "$R_DIR/$1.csv")"
    # rows the broker gave up on ("lost") in an undisturbed run make it no
    # reference: that is a failure of its own
    [ "$st" = done ] && ! cut -d, -f2 "$R_DIR/$1.csv" | grep -qx lost
}

# r_status_counts FILE: "ok N, lost N, ..." of a CSV from r_rows.
r_status_counts() {
    tail -n +2 "$1" | cut -d, -f2 | sort | uniq -c | awk '{ printf "%s%s %d", (NR > 1) ? ", " : "", $2, $1 }'
}
