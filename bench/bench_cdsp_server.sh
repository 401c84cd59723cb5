#!/bin/sh
# bench_cdsp_server.sh - design decisions on the broker: the 200-point
# explorations (Figs. 5.3-5.4) and each compromise DSP solve of Tables
# 5.1 x 5.2, every point one L27 child study flown by one worker host with
# two workers on loopback; wall time from submit to done. Report: about 10
# min per exploration, 3-5 min per solve. Run by scripts/bench (needs
# TSIMOA_BIN); prints "figure: value unit (target ..., met|missed)".
set -u
: "${TSIMOA_BIN:?set TSIMOA_BIN (scripts/bench does)}"
dir=$(mktemp -d "${TMPDIR:-/tmp}/tsimoa-bench-cdsp.XXXXXX")
pids=""
cleanup() {
    for p in $pids; do kill -TERM "$p" 2>/dev/null; done
    sleep 0.5
    for p in $pids; do kill -KILL "$p" 2>/dev/null; done
    rm -rf "$dir"
}
trap cleanup EXIT
"$TSIMOA_BIN/tsimoa-broker" --clients 'tcp://127.0.0.1:*' --workers 'tcp://127.0.0.1:*' \
    --db "$dir/b.db" --endpoints-file "$dir/ep" >"$dir/broker.log" 2>&1 &
pids="$pids $!"
i=0
while [ ! -s "$dir/ep" ] && [ $i -lt 100 ]; do sleep 0.05; i=$((i + 1)); done
clients=$(sed -n 's/^clients=//p' "$dir/ep")
workers=$(sed -n 's/^workers=//p' "$dir/ep")
[ -n "$clients" ] || { echo "bench_cdsp_server: the broker did not start" >&2; exit 1; }
"$TSIMOA_BIN/tsimoa-worker" --broker "$workers" -n 2 >"$dir/worker.log" 2>&1 &
pids="$pids $!"
sleep 0.3
echo "# bench_cdsp_server: broker + one worker host with 2 workers on loopback; every point one L27 child study"
now() { date +%s.%N; }
run() {
    label=$1 spec=$2 target=$3 report=$4
    t0=$(now)
    "$TSIMOA_BIN/tsimoa" --broker "$clients" --timeout 60000 submit "$spec" --wait >"$dir/out" 2>&1 ||
        { echo "bench_cdsp_server: $spec failed: $(tail -n 2 "$dir/out")" >&2; exit 1; }
    t1=$(now)
    awk -v a="$t0" -v b="$t1" -v l="$label" -v t="$target" -v r="$report" \
        'BEGIN { d = b - a; printf "%s: %.2f s (report %s; target < %d s, %s)\n", l, d, r, t, d < t ? "met" : "missed" }'
}
run "server explore 200 points velocity x flight_path (Fig. 5.3)" conf/studies/explore-velocity-flightpath.json 600 "~10 min"
run "server explore 200 points mass x flight_path (Fig. 5.4)" conf/studies/explore-mass-flightpath.json 600 "~10 min"
for sc in 1 2 3 4; do
    for st in 1 2 3; do
        run "server cdsp scenario $sc start $st solve" "conf/studies/cdsp-scenario$sc-start$st.json" 300 "3-5 min"
    done
done
