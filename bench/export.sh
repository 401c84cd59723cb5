#!/bin/sh
# export.sh - a study's rows out of the broker: `results --csv` of a
# 1 000 000-row MC study (bench/specs/mc.json.in, 34 columns) against the
# time the broker and two workers took to fly it; `results --csv
# --varying`, `results --json --rows` (time and the client's peak RSS)
# and `export --sqlite`; and whether the broker's side is linear in rows:
# its CPU per exported row for a 10^6-row study against a 10^5-row one.
# Each client command is timed by a small Python wrapper that also reads
# the child's peak RSS and CPU time (getrusage: ru_maxrss, ru_utime +
# ru_stime; CPU times are what to compare on a loaded machine); output
# goes to a file in the scratch directory. EXPORT_ROWS (default 1000000),
# BENCH_REPS (1).
set -u
. bench/lib.sh
rows=${EXPORT_ROWS:-1000000}
small=$((rows / 10))
reps=${BENCH_REPS:-1}
b_have_server || { echo "export: the server is not built"; exit 1; }
b_spec_mc "$B_DIR/big.json" bench-export-big "$rows" 31
b_spec_mc "$B_DIR/small.json" bench-export-small "$small" 32

cat >"$B_DIR/run.py" <<'PY'
import resource, subprocess, sys, time
out = open(sys.argv[1], "w")
u0 = resource.getrusage(resource.RUSAGE_CHILDREN)  # the interpreter's own start may have children
t = time.time()
rc = subprocess.call(sys.argv[2:], stdout=out)
u = resource.getrusage(resource.RUSAGE_CHILDREN)
cpu = u.ru_utime + u.ru_stime - u0.ru_utime - u0.ru_stime
print("%.3f %d %d %.3f" % (time.time() - t, u.ru_maxrss, rc, cpu))
PY
# timed CMD...: "SECONDS PEAK_RSS_KB RC CPU_SECONDS" of the client command (stdout to B_DIR/out)
timed() { python3 "$B_DIR/run.py" "$B_DIR/out" "$TSIMOA_BIN/tsimoa" --broker "$B_CLIENTS" --timeout 60000 "$@"; }

b_start_broker export || b_die "the broker did not start"
b_start_workers 2 || b_die "the workers did not connect"
"$B_TOOL" run "$B_CLIENTS" "$B_DIR/big.json" --reps 1 --warmup 0 --poll-us 2000 --timeout 900 \
    >"$B_DIR/fly.log" || b_die "the $rows-row study failed"
big=$(awk '$1 == "rep" { print $4 }' "$B_DIR/fly.log")
fly=$(awk '$1 == "rep" { print $6 }' "$B_DIR/fly.log")
"$B_TOOL" run "$B_CLIENTS" "$B_DIR/small.json" --reps 1 --warmup 0 --poll-us 2000 --timeout 900 \
    >"$B_DIR/fly2.log" || b_die "the $small-row study failed"
smallid=$(awk '$1 == "rep" { print $4 }' "$B_DIR/fly2.log")
# the workers are idle from here on: stop them so they take no CPU
[ -n "${B_WORKER_PID:-}" ] && b_stop "$B_WORKER_PID"; B_WORKER_PID=""
b_note "export: $rows-row MC study flown in $fly s by broker + tsimoa-worker -n 2; exports to a file, $reps run(s) each"

: >"$B_DIR/csv.t"; : >"$B_DIR/vary.t"; : >"$B_DIR/json.t"; : >"$B_DIR/json.rss"; : >"$B_DIR/sql.t"
: >"$B_DIR/cpu.big"; : >"$B_DIR/cpu.small"; : >"$B_DIR/ccsv"; : >"$B_DIR/cjson"; : >"$B_DIR/csql"
r=0
while [ $r -lt "$reps" ]; do
    c0=$(b_cpu "$B_BROKER_PID")
    set -- $(timed results "$smallid" --csv)
    [ "${3:-1}" = 0 ] || b_die "results --csv of the small study failed"
    c1=$(b_cpu "$B_BROKER_PID")
    set -- $(timed results "$big" --csv)
    [ "${3:-1}" = 0 ] || b_die "results --csv failed"
    c2=$(b_cpu "$B_BROKER_PID")
    echo "$1" >>"$B_DIR/csv.t"
    echo "$4" >>"$B_DIR/ccsv"
    lines=$(wc -l <"$B_DIR/out")
    [ "$lines" = $((rows + 1)) ] || b_die "results --csv gave $lines lines, not $((rows + 1))"
    csvbytes=$(wc -c <"$B_DIR/out")
    echo "$c0 $c1" | awk -v n="$small" '{ print 1e6 * ($2 - $1) / n }' >>"$B_DIR/cpu.small"
    echo "$c1 $c2" | awk -v n="$rows" '{ print 1e6 * ($2 - $1) / n }' >>"$B_DIR/cpu.big"
    set -- $(timed results "$big" --csv --varying)
    [ "${3:-1}" = 0 ] || b_die "results --csv --varying failed"
    echo "$1" >>"$B_DIR/vary.t"
    set -- $(timed results "$big" --json --rows)
    [ "${3:-1}" = 0 ] || b_die "results --json --rows failed"
    echo "$1" >>"$B_DIR/json.t"
    echo "$2" >>"$B_DIR/json.rss"
    echo "$4" >>"$B_DIR/cjson"
    rm -f "$B_DIR/x.db"
    set -- $(timed export "$big" --sqlite "$B_DIR/x.db")
    [ "${3:-1}" = 0 ] || b_die "export --sqlite failed"
    echo "$1" >>"$B_DIR/sql.t"
    echo "$4" >>"$B_DIR/csql"
    b_note "export run $r: csv $(tail -n 1 "$B_DIR/csv.t") s ($csvbytes bytes; client CPU $(tail -n 1 "$B_DIR/ccsv") s), --varying $(tail -n 1 "$B_DIR/vary.t") s, json $(tail -n 1 "$B_DIR/json.t") s (client peak $(tail -n 1 "$B_DIR/json.rss") kB, CPU $(tail -n 1 "$B_DIR/cjson") s), sqlite $(tail -n 1 "$B_DIR/sql.t") s (CPU $(tail -n 1 "$B_DIR/csql") s)"
    r=$((r + 1))
done
set -- $(b_stats "$B_DIR/csv.t"); csv=$1 clo=$2 chi=$3
b_info "export fly time of the $rows-row study (broker + 2 workers)" "$fly" s
b_figure "export results --csv, $rows rows" "$csv" s "$clo" "$chi" "<=" "$fly" %.2f
b_figure "export results --csv / fly time" "$(b_calc "$csv / $fly")" x "$(b_calc "$clo / $fly")" "$(b_calc "$chi / $fly")" "<=" 1 %.2f
set -- $(b_stats "$B_DIR/vary.t")
b_info "export results --csv --varying, $rows rows" "$(printf %.2f "$1")" s "two passes over the pages; reference"
set -- $(b_stats "$B_DIR/json.t")
b_info "export results --json --rows, $rows rows" "$(printf %.2f "$1")" s
set -- $(b_stats "$B_DIR/json.rss")
b_figure "export results --json --rows client peak RSS" "$(b_calc "$1 / 1024")" MB "$(b_calc "$2 / 1024")" "$(b_calc "$3 / 1024")" "<=" 200 %.1f
set -- $(b_stats "$B_DIR/sql.t")
b_info "export --sqlite, $rows rows" "$(printf %.2f "$1")" s
set -- $(b_stats "$B_DIR/ccsv"); x1=$1
set -- $(b_stats "$B_DIR/cjson"); x2=$1
set -- $(b_stats "$B_DIR/csql"); x3=$1
b_info "export client CPU, csv / json --rows / sqlite, $rows rows" "$(printf '%.2f / %.2f / %.2f' "$x1" "$x2" "$x3")" s
set -- $(b_stats "$B_DIR/cpu.small"); cs=$1
set -- $(b_stats "$B_DIR/cpu.big"); cb=$1
b_info "export broker CPU per row, $small / $rows rows" "$(printf %.2f "$cs") / $(printf %.2f "$cb")" us
b_figure "export broker CPU per row $rows / $small" "$(b_calc "$cb / ($cs > 0 ? $cs : 1e-9)")" x "$(b_calc "$cb / ($cs > 0 ? $cs : 1e-9)")" "$(b_calc "$cb / ($cs > 0 ? $cs : 1e-9)")" "<=" 1.25 %.2f
b_stop_all
