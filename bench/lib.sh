# bench/lib.sh - shell helpers for the bench/*.sh benchmarks (sourced, not
# run; scripts/bench skips it): a scratch directory removed on exit, a
# broker with a fresh store on free loopback ports (ZeroMQ wildcard ports
# and --endpoints-file), worker hosts, peak RSS from /proc, the bench
# client tool, and the figure lines scripts/bench counts:
#     NAME: VALUE UNIT (range LO..HI; target OP WANT, met|missed)
# Every process started here is stopped by the EXIT trap. Needs TSIMOA_BIN
# and TSIMOA_BUILD (scripts/bench sets both). Environment: BENCH_REPS
# (repetitions after the warm-up; each script has its own default).

: "${TSIMOA_BIN:?set TSIMOA_BIN to the directory of the built programs (scripts/bench does)}"
: "${TSIMOA_BUILD:=$(dirname "$TSIMOA_BIN")}"
B_PIDS=""
B_DIR=$(mktemp -d "${TMPDIR:-/tmp}/tsimoa-bench.XXXXXX")
B_TOOL="$TSIMOA_BUILD/bench/tool_client"
B_SPECS=$(cd "$(dirname "$0")" && pwd)/specs

b_cleanup() {
    for _bp in $B_PIDS; do kill -TERM "$_bp" 2>/dev/null; done
    for _bp in $B_PIDS; do
        _bi=0
        while kill -0 "$_bp" 2>/dev/null && [ $_bi -lt 100 ]; do sleep 0.1; _bi=$((_bi + 1)); done
        kill -KILL "$_bp" 2>/dev/null
    done
    rm -rf "$B_DIR"
}
trap b_cleanup EXIT
trap 'exit 130' INT TERM

b_note() { echo "# $*"; }
# b_die MESSAGE: say why the benchmark cannot run (exit 1: "failed to run")
b_die() { echo "# $(basename "$0" .sh): $*" >&2; exit 1; }

# b_have_server: the broker and worker programs exist and the bench tool
# was built (make bench); else explain and return 1.
b_have_server() {
    for _bp in "$TSIMOA_BIN/tsimoa-broker" "$TSIMOA_BIN/tsimoa-worker" "$B_TOOL"; do
        [ -x "$_bp" ] || { b_note "missing $_bp (make bench builds it)"; return 1; }
    done
    "$TSIMOA_BIN/tsimoa-broker" --help 2>&1 | grep -q -- --endpoints-file ||
        { b_note "this tsimoa-broker has no --endpoints-file"; return 1; }
}

# b_start_broker NAME [ARGS...]: a broker with a fresh store B_DIR/NAME.db
# on free loopback ports; sets B_CLIENTS, B_WORKERS, B_BROKER_PID, B_DB.
# BENCH_BROKER_ARGS (e.g. "--set job_ms=50") is added to every broker's
# arguments, for experiments. (Helpers here use variables prefixed _b or
# B_ only.)
b_start_broker() {
    _bn=$1; shift
    rm -f "$B_DIR/$_bn.endpoints" "$B_DIR/$_bn.db" "$B_DIR/$_bn.db-wal" "$B_DIR/$_bn.db-shm"
    "$TSIMOA_BIN/tsimoa-broker" --clients 'tcp://127.0.0.1:*' --workers 'tcp://127.0.0.1:*' \
        --db "$B_DIR/$_bn.db" --endpoints-file "$B_DIR/$_bn.endpoints" ${BENCH_BROKER_ARGS:-} "$@" \
        >>"$B_DIR/$_bn-broker.log" 2>&1 &
    B_BROKER_PID=$!
    B_PIDS="$B_PIDS $B_BROKER_PID"
    _bi=0
    while [ ! -s "$B_DIR/$_bn.endpoints" ] && [ $_bi -lt 200 ]; do
        kill -0 "$B_BROKER_PID" 2>/dev/null || break
        sleep 0.05; _bi=$((_bi + 1))
    done
    B_CLIENTS=$(sed -n 's/^clients=//p' "$B_DIR/$_bn.endpoints" 2>/dev/null)
    B_WORKERS=$(sed -n 's/^workers=//p' "$B_DIR/$_bn.endpoints" 2>/dev/null)
    B_DB="$B_DIR/$_bn.db"
    if [ -z "$B_CLIENTS" ] || [ -z "$B_WORKERS" ]; then
        tail -n 5 "$B_DIR/$_bn-broker.log" | sed 's/^/# broker: /'
        return 1
    fi
}

# b_start_workers N [ARGS...]: a worker host with N children on the
# current broker; sets B_WORKER_PID. Waits until the broker's ping counts
# N more workers (up to 10 s).
b_start_workers() {
    _bn=$1; shift
    _bb=$("$B_TOOL" workers "$B_CLIENTS" 2>/dev/null || echo 0)
    "$TSIMOA_BIN/tsimoa-worker" --broker "$B_WORKERS" -n "$_bn" "$@" >>"$B_DIR/worker.log" 2>&1 &
    B_WORKER_PID=$!
    B_PIDS="$B_PIDS $B_WORKER_PID"
    _bi=0
    while [ $_bi -lt 200 ]; do
        _bw=$("$B_TOOL" workers "$B_CLIENTS" 2>/dev/null || echo 0)
        [ "$_bw" -ge $((_bb + _bn)) ] && return 0
        sleep 0.05; _bi=$((_bi + 1))
    done
    b_note "only $_bw workers connected after 10 s"
    return 1
}

# b_stop PID: SIGTERM, wait up to 10 s (then SIGKILL); drops it from B_PIDS.
b_stop() {
    kill -TERM "$1" 2>/dev/null
    _bi=0
    while kill -0 "$1" 2>/dev/null && [ $_bi -lt 100 ]; do sleep 0.1; _bi=$((_bi + 1)); done
    kill -KILL "$1" 2>/dev/null
    wait "$1" 2>/dev/null
    B_PIDS=$(echo " $B_PIDS " | sed "s/ $1 / /")
}

# b_stop_all: stop workers then broker (started by b_start_*).
b_stop_all() {
    [ -n "${B_WORKER_PID:-}" ] && b_stop "$B_WORKER_PID"
    [ -n "${B_BROKER_PID:-}" ] && b_stop "$B_BROKER_PID"
    B_WORKER_PID=""; B_BROKER_PID=""
}

# b_peak_rss PID: the process's peak resident set (VmHWM) in kB.
b_peak_rss() { sed -n 's/^VmHWM:[[:space:]]*\([0-9]*\) kB/\1/p' "/proc/$1/status" 2>/dev/null; }
# b_rss PID: the current resident set (VmRSS) in kB.
b_rss() { sed -n 's/^VmRSS:[[:space:]]*\([0-9]*\) kB/\1/p' "/proc/$1/status" 2>/dev/null; }

# b_stored_rows DB STUDY: rows of STUDY in the store, read with the
# sqlite3 CLI ("?" without it). Schema 1 kept one row per result; the
# chunked layout (results(study, first, n, nout, out)) keeps n consecutive
# rows per entry, failed ones included.
b_stored_rows() {
    command -v sqlite3 >/dev/null 2>&1 || { echo "?"; return; }
    if sqlite3 -readonly "$1" "PRAGMA table_info(results);" 2>/dev/null | grep -q '|first|'; then
        sqlite3 -readonly "$1" "SELECT coalesce(sum(n), 0) FROM results WHERE study=$2;" 2>/dev/null
    else
        sqlite3 -readonly "$1" "SELECT count(*) FROM results WHERE study=$2;" 2>/dev/null
    fi
}

# b_spec_mc FILE NAME SAMPLES SEED: the Sec. 4.3 Monte Carlo study (the
# nine Table 4.7 dispersions of the Sec. 4.4 nominal), N samples.
b_spec_mc() {
    sed -e "s/@NAME@/$2/" -e "s/@SAMPLES@/$3/" -e "s/@SEED@/$4/" "$B_SPECS/mc.json.in" >"$1"
}

# b_stats FILE: median, min, max of the numbers in FILE (one a line),
# and the p99 (nearest rank) as "MEDIAN MIN MAX P99".
b_stats() {
    sort -g "$1" | awk '{ x[NR] = $1 } END {
        if (NR == 0) { print "nan nan nan nan"; exit }
        m = NR % 2 ? x[(NR + 1) / 2] : (x[NR / 2] + x[NR / 2 + 1]) / 2
        r = int(0.99 * NR + 0.999999); if (r < 1) r = 1; if (r > NR) r = NR
        printf "%.9g %.9g %.9g %.9g\n", m, x[1], x[NR], x[r] }'
}

# b_verdict VALUE OP WANT: "met" or "missed" (OP is >= or <=)
b_verdict() {
    awk -v v="$1" -v w="$3" -v op="$2" 'BEGIN {
        ok = (op == ">=") ? (v + 0 >= w + 0) : (v + 0 <= w + 0)
        if (v == "nan" || v == "") ok = 0
        print ok ? "met" : "missed" }'
}

# b_figure NAME VALUE UNIT LO HI OP WANT [FMT]: one figure line with its
# range and target (FMT for the numbers, default %.4g).
b_figure() {
    _bf=${8:-%.4g}
    echo "$1: $(printf "$_bf" "$2") $3 (range $(printf "$_bf" "$4")..$(printf "$_bf" "$5"); target $6 $(printf %.6g "$7") $3, $(b_verdict "$2" "$6" "$7"))"
}

# b_info NAME VALUE UNIT [COMMENT]: a figure without a target.
b_info() { echo "$1: $2 $3 (${4:-reference, no target})"; }

# b_now: seconds since the epoch with nanoseconds
b_now() { date +%s.%N; }
# b_calc EXPR: the value of an awk arithmetic expression (%.9g)
b_calc() { awk "BEGIN { printf \"%.9g\n\", $1 }"; }

# b_cpu PID: CPU seconds (user + system) used so far by PID
b_cpu() {
    cat "/proc/$1/stat" 2>/dev/null | awk -v t="$(getconf CLK_TCK)" \
        '{ sub(/^.*\) /, ""); s += $12 + $13 } END { printf "%.3f\n", s / t }'
}
# b_cpu_children PID: CPU seconds used so far by PID's live children together
b_cpu_children() {
    cat /proc/[0-9]*/stat 2>/dev/null | awk -v p="$1" -v t="$(getconf CLK_TCK)" \
        '{ sub(/^.*\) /, ""); if ($2 == p) s += $12 + $13 } END { printf "%.3f\n", s / t }'
}
# b_sys_cpu: machine-wide busy and total CPU seconds so far ("BUSY TOTAL",
# from /proc/stat; busy = user + nice + system + irq + softirq + steal)
b_sys_cpu() {
    awk -v t="$(getconf CLK_TCK)" '$1 == "cpu" {
        busy = $2 + $3 + $4 + $7 + $8 + $9; tot = busy + $5 + $6
        printf "%.3f %.3f\n", busy / t, tot / t; exit }' /proc/stat
}
