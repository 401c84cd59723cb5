#!/bin/sh
# load_status.sh - 100 clients polling a study's status at 100 Hz while the
# study runs: the study's throughput with and without the load, the status
# latency percentiles (tests/tools/statusload), and where the CPU goes.
# Run by scripts/bench (TSIMOA_BIN, TSIMOA_BUILD set); figures one a line:
#   figure: value unit (target ..., met|missed)
# Everything runs on this machine: the clients take CPU from the workers as
# much as the broker does, so the bench also gives the CPU per status reply
# of the broker and of the clients. Two worker settings are measured: the
# children at the supervisor's priority (nice 0) and at nice 10 (the
# default, and conf/worker.conf's setting for a host shared with the
# broker).
# First, one client asks the status every 50 ms through the whole of a large
# study (LOAD_BIG_ROWS rows of the sumsq6 model, default 10^7) from submit to
# one second after it is done, its analysis included: p99 and max latency,
# requests lost, how long the tables took after the last row (the broker's
# log) and the broker's peak RSS.
# Env: LOAD_ROWS (default 100000), LOAD_CLIENTS (100), LOAD_HZ (100),
# LOAD_SECONDS (10, the latency run), LOAD_NICE ("0 10": worker settings; empty:
# the large study alone),
# LOAD_BROKER_ARGS (extra tsimoa-broker flags), LOAD_BIG_ROWS (10000000; 0
# skips the large study).
set -u
: "${TSIMOA_BIN:?run through scripts/bench}"
: "${TSIMOA_BUILD:=$(cd "$TSIMOA_BIN/.." && pwd)}"
TSIMOA_TOOLS=$TSIMOA_BUILD/tests/tools
export TSIMOA_TOOLS TSIMOA_MODE=short
. tests/integration/reliability_lib.inc
load=$TSIMOA_TOOLS/statusload
[ -x "$load" ] || { echo "# load_status: $load not built (make tests)"; exit 1; }
rows=${LOAD_ROWS:-100000}
nc=${LOAD_CLIENTS:-100}
hz=${LOAD_HZ:-100}
secs=${LOAD_SECONDS:-10}
r_spec "$R_DIR/load.json" load "$rows" 61 0.02
# the latency run's study must outlast the run
r_spec "$R_DIR/long.json" long "$((rows * 4))" 62 0.02

cpu() { awk '{ sub(/^.*\) /, ""); print $12 + $13 }' "/proc/$1/stat" 2>/dev/null || echo 0; }
tck=$(getconf CLK_TCK)

run_study() { # NAME WITH_LOAD NICE -> prints rows/s
    # shellcheck disable=SC2086
    r_start_broker "$1" ${LOAD_BROKER_ARGS:-} >/dev/null || return 1
    r_start_workers "$1" 2 --set nice="$3"
    sleep 0.5
    id=$(r_submit "$R_DIR/load.json")
    if [ "$2" = 1 ]; then
        "$load" --endpoint "$R_CLIENTS" --study "$id" --clients "$nc" --hz "$hz" --seconds 3600 \
            >"$R_DIR/load.out" 2>&1 &
        lp=$!
    fi
    st=$(r_wait "$id" 3600)
    el=$(r_field "$id" elapsed)
    [ "$2" = 1 ] && { kill "$lp" 2>/dev/null; wait "$lp" 2>/dev/null; }
    r_stop "$R_WORKER_PID"; r_stop "$R_BROKER_PID"
    [ "$st" = done ] || return 1
    # the broker's own running time of the study (first job to last row)
    echo "$rows ${el:-0}" | awk '{ printf "%.0f\n", ($2 > 0) ? $1 / $2 : 0 }'
}

latency_run() { # NICE: status latency and CPU while a study runs
    # shellcheck disable=SC2086
    r_start_broker "lat$1" ${LOAD_BROKER_ARGS:-} >/dev/null && r_start_workers "lat$1" 2 --set nice="$1"
    id=$(r_submit "$R_DIR/long.json")
    while [ "$(r_field "$id" rows_done)" = 0 ]; do sleep 0.1; done
    b0=$(cpu "$R_BROKER_PID"); w0=0
    for k in $(r_children "$R_WORKER_PID"); do w0=$((w0 + $(cpu "$k"))); done
    "$load" --endpoint "$R_CLIENTS" --study "$id" --clients "$nc" --hz "$hz" --seconds "$secs" \
        >"$R_DIR/lat.out" 2>&1
    b1=$(cpu "$R_BROKER_PID"); w1=0
    for k in $(r_children "$R_WORKER_PID"); do w1=$((w1 + $(cpu "$k"))); done
    r_stop "$R_WORKER_PID"; r_stop "$R_BROKER_PID"
    sed 's/^/# /' "$R_DIR/lat.out"
    echo "$((b1 - b0)) $((w1 - w0))" >"$R_DIR/lat.cpu"
}

# slow_steps NAME: the loop steps over slow_step_ms in that run, from the
# summary the broker logs when it stops ("N (kind: n, ...)", "0" if none)
slow_steps() {
    sed -n 's/.* loop: \(.*\): \([0-9]*\) steps over slow_step_ms.* the longest \([0-9.]*\) ms.*/\1 \2 \3/p' \
        "$R_DIR/$1-broker.log" | awk '{ n = $(NF - 1); t += n; k = $0; sub(/ [0-9]+ [0-9.]+$/, "", k)
            s = s (s ? ", " : "") k ": " n " (longest " $NF " ms)" }
            END { printf "%d%s\n", t, t ? " (" s ")" : "" }'
}

verdict() { awk -v x="$1" -v t="$2" 'BEGIN { print (x + 0 < t + 0) ? "met" : "missed" }'; }
verdict_le() { awk -v x="$1" -v t="$2" 'BEGIN { print (x != "" && x + 0 <= t + 0) ? "met" : "missed" }'; }

big=${LOAD_BIG_ROWS:-10000000}
if [ "$big" -gt 0 ]; then
    cat >"$R_DIR/big.json" <<SPEC
{"name": "big", "kind": "mc", "model": "sumsq6",
 "factors": [{"name": "x1", "dist": "normal", "sigma": 1}, {"name": "x2", "dist": "normal", "sigma": 1},
             {"name": "x3", "dist": "normal", "sigma": 1}, {"name": "x4", "dist": "normal", "sigma": 1},
             {"name": "x5", "dist": "normal", "sigma": 1}, {"name": "x6", "dist": "normal", "sigma": 1}],
 "design": {"samples": $big, "seed": 63}}
SPEC
    # shellcheck disable=SC2086
    r_start_broker whole ${LOAD_BROKER_ARGS:-} >/dev/null && r_start_workers whole 2
    sleep 0.5
    id=$(r_submit "$R_DIR/big.json")
    "$load" --endpoint "$R_CLIENTS" --study "$id" --clients 1 --hz 20 --seconds 3600 \
        --until-done 1 --slow-ms 100 >"$R_DIR/whole.out" 2>&1
    st=$(r_state "$id")
    rss=$(sed -n 's/^VmHWM:[[:space:]]*\([0-9]*\) kB/\1/p' "/proc/$R_BROKER_PID/status")
    r_stop "$R_WORKER_PID"; r_stop "$R_BROKER_PID"
    sed 's/^/# /' "$R_DIR/whole.out"
    p99=$(sed -n 's/.* p99 \([0-9.]*\) .*/\1/p' "$R_DIR/whole.out")
    mx=$(sed -n 's/.* max \([0-9.]*\).*/\1/p' "$R_DIR/whole.out")
    lost=$(sed -n 's/.* lost \([0-9]*\) .*/\1/p' "$R_DIR/whole.out")
    replies=$(sed -n 's/.* replies \([0-9]*\) .*/\1/p' "$R_DIR/whole.out")
    ready=$(sed -n 's/.*tables ready \([0-9.]*\) s after its last row.*/\1/p' "$R_DIR/whole-broker.log" | tail -n 1)
    [ "$lost" = 0 ] || mx=lost
    echo "status every 50 ms through a $big-row study, p99: $p99 ms ($replies replies, study $st; target <= 10 ms, $(verdict_le "$p99" 10))"
    echo "status every 50 ms through a $big-row study, max: $mx ms (lost $lost; target <= 100 ms, $(verdict_le "$mx" 100))"
    echo "tables of a $big-row study after its last row: ${ready:-?} s (target <= 1 s, $(verdict_le "${ready:-}" 1))"
    echo "loop steps over 10 ms through the $big-row study: $(slow_steps whole) (reference)"
    echo "broker peak RSS, $big-row study: $(awk -v k="${rss:-0}" 'BEGIN { printf "%.1f", k / 1024 }') MB (target <= 128 MB, $(verdict_le "$(awk -v k="${rss:-0}" 'BEGIN { print k / 1024 }')" 128))"
fi
for ni in ${LOAD_NICE-0 10}; do
    base=$(run_study "quiet$ni" 0 "$ni") ||
        { echo "# load_status: the undisturbed study did not complete (nice $ni)"; exit 1; }
    loaded=$(run_study "loaded$ni" 1 "$ni") ||
        { echo "# load_status: the loaded study did not complete (nice $ni)"; exit 1; }
    latency_run "$ni"
    drop=$(echo "$base $loaded" | awk '{ printf "%.1f", 100 * (1 - $2 / $1) }')
    p99=$(sed -n 's/.* p99 \([0-9.]*\) .*/\1/p' "$R_DIR/lat.out")
    p50=$(sed -n 's/.* p50 \([0-9.]*\) .*/\1/p' "$R_DIR/lat.out")
    replies=$(sed -n 's/.* replies \([0-9]*\) .*/\1/p' "$R_DIR/lat.out")
    lost=$(sed -n 's/.* lost \([0-9]*\) .*/\1/p' "$R_DIR/lat.out")
    lcpu=$(sed -n 's/^statusload cpu_s //p' "$R_DIR/lat.out")
    read -r bt wt <"$R_DIR/lat.cpu"
    w="workers at nice $ni"
    echo "study throughput, $w, no status load: $base rows/s (reference, $rows-row LifeSat MC, 2 workers)"
    echo "study throughput, $w, $nc clients x $hz Hz status: $loaded rows/s (reference)"
    echo "throughput drop under status load, $w: $drop % (target < 20 %, $(verdict "$drop" 20))"
    echo "loop steps over 10 ms, $w, under status load: $(slow_steps "lat$ni") (reference)"
    echo "status replies, $w: $replies in $secs s ($nc clients x $hz Hz asked; lost $lost; reference)"
    echo "status latency p50, $w: $p50 ms (reference)"
    echo "status latency p99, $w: $p99 ms (target < 10 ms, $(verdict "$p99" 10))"
    echo "$bt $tck $lcpu $wt $replies $secs" | awk -v w="$w" '{
        b = $1 / $2; l = $3; k = $4 / $2; n = ($5 > 0) ? $5 : 1
        printf "CPU per status reply, %s: broker %.1f us, clients %.1f us (reference)\n", w, 1e6 * b / n, 1e6 * l / n
        printf "CPU shares, %s: broker %.2f, clients %.2f, workers %.2f of 2 cores over %d s (reference)\n", w, b / $6, l / $6, k / $6, $6 }'
done
