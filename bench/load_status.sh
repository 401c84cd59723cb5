#!/bin/sh
# load_status.sh - 100 clients polling a study's status at 100 Hz while the
# study runs: the study's throughput with and without the load, and the
# status latency percentiles (tests/tools/statusload). Run by scripts/bench
# (TSIMOA_BIN, TSIMOA_BUILD set); figures one a line:
#   figure: value unit (target ..., met|missed)
# Env: LOAD_ROWS (default 20000), LOAD_CLIENTS (100), LOAD_HZ (100).
set -u
: "${TSIMOA_BIN:?run through scripts/bench}"
: "${TSIMOA_BUILD:=$(cd "$TSIMOA_BIN/.." && pwd)}"
TSIMOA_TOOLS=$TSIMOA_BUILD/tests/tools
export TSIMOA_TOOLS TSIMOA_MODE=short
. tests/integration/reliability_lib.inc
load=$TSIMOA_TOOLS/statusload
[ -x "$load" ] || { echo "# load_status: $load not built (make tests)"; exit 1; }
rows=${LOAD_ROWS:-20000}
nc=${LOAD_CLIENTS:-100}
hz=${LOAD_HZ:-100}
r_spec "$R_DIR/load.json" load "$rows" 61 0.02

run_study() { # NAME WITH_LOAD -> prints rows/s
    r_start_broker "$1" >/dev/null || return 1
    r_start_workers "$1" 2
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
base=$(run_study quiet 0) || { echo "# load_status: the undisturbed study did not complete"; exit 1; }
# the load for a fixed time while a study runs, measured separately
loaded=$(run_study loaded 1) || { echo "# load_status: the loaded study did not complete"; exit 1; }
r_start_broker lat >/dev/null && r_start_workers lat 2
id=$(r_submit "$R_DIR/load.json")
"$load" --endpoint "$R_CLIENTS" --study "$id" --clients "$nc" --hz "$hz" --seconds 10 >"$R_DIR/lat.out" 2>&1
r_stop "$R_WORKER_PID"; r_stop "$R_BROKER_PID"
sed 's/^/# /' "$R_DIR/lat.out"
drop=$(echo "$base $loaded" | awk '{ printf "%.1f", 100 * (1 - $2 / $1) }')
p99=$(sed -n 's/.* p99 \([0-9.]*\) .*/\1/p' "$R_DIR/lat.out")
p50=$(sed -n 's/.* p50 \([0-9.]*\) .*/\1/p' "$R_DIR/lat.out")
rate=$(sed -n 's/.* rate \([0-9]*\)\/s.*/\1/p' "$R_DIR/lat.out")
lost=$(sed -n 's/.* lost \([0-9]*\) .*/\1/p' "$R_DIR/lat.out")
verdict() { awk -v x="$1" -v t="$2" 'BEGIN { print (x + 0 < t + 0) ? "met" : "missed" }'; }
echo "study throughput, no status load: $base rows/s (reference, $rows-row LifeSat MC, 2 workers)"
echo "study throughput, $nc clients x $hz Hz status: $loaded rows/s (reference)"
echo "throughput drop under status load: $drop % (target < 20 %, $(verdict "$drop" 20))"
echo "status replies: $rate /s ($nc clients x $hz Hz asked; lost $lost; reference)"
echo "status latency p50: $p50 ms (reference)"
echo "status latency p99: $p99 ms (target < 10 ms, $(verdict "$p99" 10))"
