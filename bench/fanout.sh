#!/bin/sh
# fanout.sh - how many worker cores one broker feeds (protocol version 3:
# jobs are row ranges, workers generate their rows, results come back as a
# binary data frame), from /proc CPU times:
#
#  - fan-out: a 10^6-row Sec. 4.3 LifeSat Monte Carlo (bench/specs/
#    mc.json.in, seed 15) through a broker and tsimoa-worker -n 2; the
#    workers' CPU per row over the broker's CPU per row (the broker's
#    whole process: loop, store, analysis thread), from submit to the
#    last row stored (the flight phase: what one broker can feed; the
#    broker's CPU then from its own log line "all N rows stored,
#    analysing (broker CPU X s ...)") and to the tables stored. Target
#    >= 8. A reference: a second 10^6-row study on the same broker 10 s
#    later (what a broker that has run a large study before does: its
#    analysis reuses the big buffers, base/bigbuf.h, where the first one
#    faults in fresh memory). BENCH_FANOUT_1E7=1 adds a 10^7-row run, with
#    the broker's peak RSS (target <= 128 MB).
#  - worker CPU per row against the in-process batch kernel on the same
#    rows (tool_client kernel: study_rows + model_run_batch on one core,
#    what a worker does per row besides the protocol). Target <= 1.1 x.
#    Reference: the kernel as two copies at once on the two cores, as the
#    two worker children run (does sharing the cores slow the kernel?).
#  - broker capacity with a null model: a 10^6-row Monte Carlo of sumsq6
#    (a sum of six squares, nanoseconds a row: the workers answer at once)
#    with 1, 2 and 4 worker processes; rows/s submit to the last row
#    stored, and the broker's CPU per row. On a 2-core machine 4 workers share the cores
#    with the broker. Reference figures, no target.
# One run each (BENCH_REPS is not used: these are long); a fresh broker
# and store per run, after a 20 000-row warm-up study.
set -u
. bench/lib.sh
b_have_server || { echo "fanout 10^6 rows workers/broker CPU: n/a x (the server is not built; target >= 8, missed)"; exit 0; }

warm="$B_DIR/warm.json"
b_spec_mc "$warm" bench-fanout-warm 20000 16
null_spec() {
    cat >"$1" <<EOF
{"name": "$2", "kind": "mc", "model": "sumsq6",
 "factors": [{"name": "x1", "dist": "normal", "sigma": 1}, {"name": "x2", "dist": "normal", "sigma": 1},
             {"name": "x3", "dist": "uniform", "tolerance": 1}, {"name": "x4", "dist": "normal", "sigma": 2},
             {"name": "x5", "dist": "normal", "sigma": 1}, {"name": "x6", "dist": "uniform", "tolerance": 3}],
 "design": {"samples": $3, "seed": $4}}
EOF
}

# fan_field ID FIELD: a field of the study's status ("" if no answer)
fan_field() {
    "$TSIMOA_BIN/tsimoa" --broker "$B_CLIENTS" --json status "$1" </dev/null 2>/dev/null |
        tr -d ' \t\n' | sed -n "s/.*\"$2\":\"*\([a-z0-9.e+-]*\).*/\1/p"
}

# fan_study SPEC ROWS: one study on the running broker; sets secs (submit
# to done), fsecs (submit to the last row stored), cb and cbf (broker CPU
# s in all and until the last row), cw and cwf (workers CPU s)
fan_study() {
    cb0=$(b_cpu "$B_BROKER_PID"); cw0=$(b_cpu_children "$B_WORKER_PID"); t0=$(b_now)
    id=$("$TSIMOA_BIN/tsimoa" --broker "$B_CLIENTS" submit "$1" </dev/null | sed -n 's/.* as study \([0-9]*\).*/\1/p')
    [ -n "$id" ] || b_die "the $2-row study was not submitted"
    cbf=""; _fi=0
    while [ $_fi -lt 30000 ]; do
        _st=$(fan_field "$id" state)
        if [ -z "$cbf" ] && [ "$(fan_field "$id" rows_done)" = "$2" ]; then
            cbf=$(b_calc "$(b_cpu "$B_BROKER_PID") - $cb0"); fsecs=$(b_calc "$(b_now) - $t0")
            cwf=$(b_calc "$(b_cpu_children "$B_WORKER_PID") - $cw0")
        fi
        case "$_st" in done) break ;; failed | cancelled) b_die "the $2-row study $_st" ;; esac
        sleep 0.1; _fi=$((_fi + 1))
    done
    secs=$(b_calc "$(b_now) - $t0")
    cb=$(b_calc "$(b_cpu "$B_BROKER_PID") - $cb0")
    cw=$(b_calc "$(b_cpu_children "$B_WORKER_PID") - $cw0")
    [ -n "$cbf" ] || { cbf=$cb; fsecs=$secs; cwf=$cw; }
    # the broker's own CPU time when the last row was stored (its log
    # line "all N rows stored, analysing (broker CPU X s ...)"): the poll
    # above sees the last row up to a poll and a client start late, and
    # would count the analysis thread's CPU meanwhile
    _lc=$(sed -n "s/.*study $id \".*\": all $2 rows stored, analysing (broker CPU \([0-9.]*\) s.*/\1/p" \
        "$B_DIR/$fan_name-broker.log" | tail -1)
    [ -n "$_lc" ] && cbf=$(b_calc "$_lc - $cb0")
}

# fan_run SPEC WORKERS ROWS [SPEC2]: a fresh broker and WORKERS worker
# processes, the warm-up, then SPEC (fan_study's figures; rss: the
# broker's peak RSS, kB). With SPEC2, 10 s later a second study of ROWS
# rows on the same broker, its figures in secs2, cb2, cw2.
fan_run() {
    fan_name="fan$2-$3"
    b_start_broker "$fan_name" || b_die "the broker did not start"
    b_start_workers "$2" || b_die "the workers did not connect"
    "$B_TOOL" run "$B_CLIENTS" "$warm" --reps 0 --warmup 1 >/dev/null || b_die "the warm-up failed"
    if [ -n "${4:-}" ]; then
        fan_study "$1" "$3"
        _s=$secs; _fs=$fsecs; _cb=$cb; _cbf=$cbf; _cw=$cw; _cwf=$cwf
        sleep 10
        fan_study "$4" "$3"
        secs2=$secs; cb2=$cb; cw2=$cw
        secs=$_s; fsecs=$_fs; cb=$_cb; cbf=$_cbf; cw=$_cw; cwf=$_cwf
    else
        fan_study "$1" "$3"
    fi
    rss=$(b_peak_rss "$B_BROKER_PID")
    b_stop_all
}

# --- fan-out and the workers' cost per row (LifeSat)
spec="$B_DIR/mc1m.json"
b_spec_mc "$spec" bench-fanout-1m 1000000 15
b_spec_mc "$B_DIR/mc1m-2.json" bench-fanout-1m-2 1000000 16
fan_run "$spec" 2 1000000 "$B_DIR/mc1m-2.json"
fo6=$(b_calc "$cw / $cb"); fo6f=$(b_calc "$cwf / $cbf")
wrow=$(b_calc "1e6 * $cw / 1e6")
b_note "fanout: 10^6-row LifeSat MC, broker + tsimoa-worker -n 2: last row stored after $(printf %.2f "$fsecs") s, tables after $(printf %.2f "$secs") s; CPU per row: workers $(printf %.3f "$wrow") us, broker $(b_calc "1e6 * $cbf / 1e6" | xargs printf %.3f) us until the last row, $(b_calc "1e6 * $cb / 1e6" | xargs printf %.3f) us with the analysis"
b_figure "fanout 10^6 rows: workers CPU / broker CPU (flight phase)" "$fo6f" x "$fo6f" "$fo6f" ">=" 8 %.2f
b_figure "fanout 10^6 rows: workers CPU / broker CPU (submit to tables)" "$fo6" x "$fo6" "$fo6" ">=" 8 %.2f
b_info "fanout 10^6 rows, a second study on the same broker 10 s later: workers CPU / broker CPU (submit to tables)" \
    "$(b_calc "$cw2 / $cb2" | xargs printf %.2f)" x \
    "the broker's analysis reuses the big buffers of the first (base/bigbuf.h); tables after $(printf %.2f "$secs2") s; CPU per row: workers $(b_calc "1e6 * $cw2 / 1e6" | xargs printf %.3f) us, broker $(b_calc "1e6 * $cb2 / 1e6" | xargs printf %.3f) us; reference"
# the kernel's CPU time (times: the children's user and system), not its
# wall time, which a loaded machine stretches
if ( "$B_TOOL" kernel "$spec" --rows 200000 --reps 3 >"$B_DIR/kernel.log" 2>"$B_DIR/kernel.err"; times ) \
    >"$B_DIR/times.log" 2>&1; then
    kcpu=$(sed -n 2p "$B_DIR/times.log" | awk '{ n = split($0, f, " "); s = 0
        for (i = 1; i <= n; i++) { split(f[i], p, "m"); s += p[1] * 60 + p[2] } print s }')
    kus=$(b_calc "1e6 * $kcpu / (4 * 200000)") # a warm-up and 3 rounds
    awk '{ print 1e6 * $7 / $3 }' "$B_DIR/kernel.log" >"$B_DIR/fly.us"
    awk '{ print 1e6 * ($5 + $7) / $3 }' "$B_DIR/kernel.log" >"$B_DIR/kernel.us"
    set -- $(b_stats "$B_DIR/kernel.us")
    b_info "fanout in-process batch kernel (rows + model, one core)" "$(printf %.3f "$kus")" us/row \
        "CPU time of 4 x 200 000 rows of the same study (study_rows + model_run_batch); wall time $(printf %.3f "$1") us/row median"
    b_figure "fanout worker CPU per row / in-process batch kernel" "$(b_calc "$wrow / $kus")" x \
        "$(b_calc "$wrow / $kus")" "$(b_calc "$wrow / $kus")" "<=" 1.1 %.3f
    # reference: the kernel as the workers run, two copies at once on the
    # two cores (each core shared with the other's caches and the
    # machine's other work, as a worker child's is), not alone
    if ( "$B_TOOL" kernel "$spec" --rows 200000 --reps 3 >/dev/null 2>&1 &
         "$B_TOOL" kernel "$spec" --rows 200000 --reps 3 >/dev/null 2>&1; _k2=$?
         wait $! && [ "$_k2" = 0 ]; _k2=$?; times; exit $_k2 ) >"$B_DIR/times2.log" 2>&1; then
        k2cpu=$(sed -n 2p "$B_DIR/times2.log" | awk '{ n = split($0, f, " "); s = 0
            for (i = 1; i <= n; i++) { split(f[i], p, "m"); s += p[1] * 60 + p[2] } print s }')
        k2us=$(b_calc "1e6 * $k2cpu / (2 * 4 * 200000)")
        b_info "fanout in-process batch kernel, two copies at once (reference)" "$(printf %.3f "$k2us")" us/row \
            "CPU per row of two tool_client kernel processes on the same 200 000 rows each at the same time, the two cores busy as with the two worker children; worker CPU per row / this: $(b_calc "$wrow / $k2us" | xargs printf %.3f) x; reference, no target"
    fi
else
    b_note "tool_client kernel failed: $(cat "$B_DIR/kernel.err")"
    echo "fanout worker CPU per row / in-process batch kernel: n/a x (no kernel figure; target <= 1.1, missed)"
fi
# --- the broker's CPU per row against the study's size
b_spec_mc "$B_DIR/mc100k.json" bench-fanout-100k 100000 19
fan_run "$B_DIR/mc100k.json" 2 100000
b5=$(b_calc "1e6 * $cbf / 1e5")
b_info "fanout 10^5 rows: broker CPU per row (flight phase)" "$(printf %.3f "$b5")" us/row \
    "10^5-row LifeSat MC, last row stored after $(printf %.2f "$fsecs") s; workers $(b_calc "1e6 * $cwf / 1e5" | xargs printf %.3f) us/row; reference"
if [ "${BENCH_FANOUT_1E7:-0}" = 1 ]; then
    b_spec_mc "$B_DIR/mc10m.json" bench-fanout-10m 10000000 17
    fan_run "$B_DIR/mc10m.json" 2 10000000
    b7=$(b_calc "1e6 * $cbf / 1e7")
    b_note "fanout: 10^7 rows: last row after $fsecs s, tables after $secs s, CPU broker $cbf s until the last row ($cb s in all), workers $cwf s until the last row; broker $(printf %.3f "$b7") us/row until the last row"
    b_figure "fanout 10^7 rows: workers CPU / broker CPU (flight phase)" "$(b_calc "$cwf / $cbf")" x \
        "$(b_calc "$cwf / $cbf")" "$(b_calc "$cwf / $cbf")" ">=" 8 %.2f
    b_figure "fanout broker CPU per row, flight phase, 10^7 / 10^5 rows" "$(b_calc "$b7 / $b5")" x \
        "$(b_calc "$b7 / $b5")" "$(b_calc "$b7 / $b5")" "<=" 1.2 %.3f
    b_figure "fanout 10^7 LifeSat rows: broker peak RSS" "$(b_calc "$rss / 1024")" MB \
        "$(b_calc "$rss / 1024")" "$(b_calc "$rss / 1024")" "<=" 128 %.1f
fi

# --- broker capacity with a null model
null_spec "$B_DIR/null.json" bench-fanout-null 1000000 18
for n in 1 2 4; do
    fan_run "$B_DIR/null.json" "$n" 1000000
    b_info "fanout null model, $n worker process$( [ "$n" = 1 ] || echo es): broker capacity" \
        "$(b_calc "1e6 / $fsecs" | xargs printf %.0f)" rows/s \
        "10^6 sumsq6 rows stored $(printf %.2f "$fsecs") s after submit (tables after $(printf %.2f "$secs") s); CPU per row until the last row: broker $(printf %.3f "$cbf") us, workers $(printf %.3f "$cwf") us; reference"
done
