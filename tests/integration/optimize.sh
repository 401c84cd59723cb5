#!/bin/sh
# optimize.sh - the `optimize` and `explore` study kinds on a real broker
# with workers: the compromise DSP of scenario 1 from start 1
# against Table 5.3, `tsimoa results` in the Table 5.3 layout, the
# convergence and contour plots, an exploration's grid values equal to
# single studies at the same points, and a broker killed (-9) in the middle
# of an optimisation resuming to the same answer as an undisturbed run.
. "$(dirname "$0")/worker_lib.inc"

conf=conf/studies
t_start_broker opt
t_check "the broker is up" [ -n "$T_CLIENTS" ]
t_start_workers opt 2
id=$(t_submit "$conf/cdsp-scenario1-start1.json")
t_need "$id" "submitted scenario 1 from start 1 (see the broker log)"
t_wait "$id"
t_check "scenario 1 from start 1 finishes" [ "$(t_state "$id")" = done ]
t_client results "$id" >"$T_DIR/r1.txt"
t_client --json results "$id" >"$T_DIR/r1.json"
val() { jq -r "[.. | objects | select(.name? == \"$2\") | .value][0]" "$1"; }
# within A B TOL: both are numbers and |A - B| <= TOL
within() {
    awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN {
        num = "^[-+]?[0-9]*\\.?[0-9]+([eE][-+]?[0-9]+)?$"
        if (a !~ num || b !~ num) exit 1
        d = a - b; if (d < 0) d = -d; exit !(d <= t) }'
}
t_check "mean latitude 33.600 +- 0.005" within "$(val "$T_DIR/r1.json" mean_latitude)" 33.6 0.005
t_check "sigma within 6 % of 0.215" within "$(val "$T_DIR/r1.json" sigma_latitude)" 0.215 0.0129
t_check "SN within 0.5 dB of 13.18" within "$(val "$T_DIR/r1.json" sn_latitude)" 13.18 0.5
j1_ok() {
    [ "$(jq '[.. | objects | select(.name? == "max_accel") | .violated][0]' "$T_DIR/r1.json")" = false ] &&
        within "$(val "$T_DIR/r1.json" mean_peak_accel)" 132.43 1.99
}
t_check "J1 below 140 (not flagged) and within 1.5 % of 132.43" j1_ok
t_check "results show the Table 5.3 layout" grep -q "goal sigma (0/1)" "$T_DIR/r1.txt"
t_check "results show the iteration history" grep -q "Iteration history" "$T_DIR/r1.txt"
t_check "results' status line shows the parent's child studies, not 0/0 rows" \
    grep -Eq "^study $id cdsp-scenario1-start1: done, [0-9.]+ s elapsed, [0-9]+ child studies$" "$T_DIR/r1.txt"
t_client list >"$T_DIR/list.txt"
t_check "list shows the parent's child studies in its rows column" \
    grep -Eq "^ +$id  done +children=[0-9]+ +0  optimize .* cdsp-scenario1-start1$" "$T_DIR/list.txt"
t_check "the answer took 16 L27 children" [ "$(jq '[.. | objects | select(.kind? == "cdsp") | .evaluations][0]' "$T_DIR/r1.json")" = 16 ]
t_client plot "$id" --convergence -o "$T_DIR/conv.png" >/dev/null 2>"$T_DIR/plot.err"
t_check "plot --convergence writes a PNG" [ -s "$T_DIR/conv.png" ]

# Exploration: points 1 and 200 of Fig. 5.3 against single L27 studies.
eid=$(t_submit "$conf/explore-velocity-flightpath.json")
t_need "$eid" "submitted the exploration"
t_wait "$eid"
t_check "the 200-point exploration finishes" [ "$(t_state "$eid")" = done ]
t_client --json results "$eid" >"$T_DIR/e.json"
t_check "it has 200 points" [ "$(jq '.tables.items[] | select(.kind == "explore") | .points | length' "$T_DIR/e.json")" = 200 ]
single() {
    cat >"$T_DIR/single-$1.json" <<SPEC
{"name":"single-$1","kind":"oa","model":"lifesat",
 "nominal":{"latitude":44.2,"mass":1560,"velocity":$2,"flight_path":$3},"frame":"spherical",
 "factors":[{"name":"density","dist":"normal","sigma_pct":10},{"name":"mass","dist":"uniform","tolerance_pct":5},
  {"name":"drag","dist":"normal","sigma_pct":1.6666666666666667},{"name":"velocity","dist":"normal","sigma_pct":0.66666666666666674},
  {"name":"flight_path","dist":"normal","sigma_pct":0.25},{"name":"altitude","dist":"normal","sigma":250},
  {"name":"latitude","dist":"normal","sigma":0.05},{"name":"azimuth","dist":"normal","sigma_pct":0.33333333333333337},
  {"name":"longitude","dist":"normal","sigma":0.1}],
 "design":{"array":"L27","columns":[1,2,3,4,5,6,7,8,9]},"responses":["latitude","peak_accel"]}
SPEC
    sid=$(t_submit "$T_DIR/single-$1.json")
    t_wait "$sid"
    t_client --json results "$sid" >"$T_DIR/single-$1.out"
}
for k in 0 199; do
    x=$(jq -c ".tables.items[] | select(.kind == \"explore\") | .points[$k].x" "$T_DIR/e.json")
    v=$(echo "$x" | jq '.[0]'); g=$(echo "$x" | jq '.[1]')
    single "$k" "$v" "$g"
    em=$(jq ".tables.items[] | select(.kind == \"explore\") | .points[$k].r[0]" "$T_DIR/e.json")
    es=$(jq ".tables.items[] | select(.kind == \"explore\") | .points[$k].r[1]" "$T_DIR/e.json")
    ea=$(jq ".tables.items[] | select(.kind == \"explore\") | .points[$k].r[3]" "$T_DIR/e.json")
    sm=$(jq '[.. | objects | select(.kind? == "stats" and .name? == "latitude") | .mean][0]' "$T_DIR/single-$k.out")
    ss=$(jq '[.. | objects | select(.kind? == "stats" and .name? == "latitude") | .sd][0]' "$T_DIR/single-$k.out")
    sa=$(jq '[.. | objects | select(.kind? == "stats" and .name? == "peak_accel") | .mean][0]' "$T_DIR/single-$k.out")
    t_check "exploration point $((k + 1)) ($v, $g): mean latitude equals a single study's ($em, $sm)" within "$em" "$sm" 1e-9
    t_check "exploration point $((k + 1)): sigma equals a single study's ($es, $ss)" within "$es" "$ss" 1e-9
    t_check "exploration point $((k + 1)): mean peak_accel equals a single study's" within "$ea" "$sa" 1e-7
done
t_client plot "$eid" --contour sigma_latitude --x velocity --y flight_path -o "$T_DIR/contour.png" >/dev/null 2>>"$T_DIR/plot.err"
t_check "plot --contour writes a PNG" [ -s "$T_DIR/contour.png" ]
t_client plot "$eid" --contour sigma --x velocity --y flight_path -o "$T_DIR/c2.png" 2>"$T_DIR/c2.err"
c2rc=$?
t_check "plot --contour of an unknown response exits 2 naming the known ones" \
    sh -c "[ $c2rc -eq 2 ] && grep -q sigma_latitude '$T_DIR/c2.err'"

# Undisturbed scenario 2 from start 1 (224 L27 children), for reference.
rid=$(t_submit "$conf/cdsp-scenario2-start1.json")
t_wait "$rid"
t_client --json results "$rid" | jq -c '[.. | objects | select(.kind? == "cdsp")][0] | [.variables, .z, .iterations, .evaluations]' >"$T_DIR/ref.txt"
t_check "scenario 2 from start 1 reaches SN >= 13.0" awk -v s="$(t_client --json results "$rid" | jq '[.. | objects | select(.name? == "sn_latitude") | .value][0]')" 'BEGIN { exit !(s >= 13.0) }'
t_stop "$T_BROKER_PID"
t_stop "$T_WORKER_PID"

# The same on a fresh broker, killed -9 mid-way and restarted on its store.
# Its workers are throttled (row_delay_us: each row takes at least 2 ms, in
# sleep): the 224 L27 points need at least 224 x 27 x 2 ms / 2 = 6 s
# however fast the machine, so the kill after 40 of them comes mid-way.
t_start_broker kill
t_start_workers kill 2 --set row_delay_us=2000
kid=$(t_submit "$conf/cdsp-scenario2-start1.json")
t_need "$kid" "submitted scenario 2 to the broker to be killed"
i=0
while [ "$(t_client list 2>/dev/null | grep -c 'cdsp-scenario2-start1-pt')" -lt 40 ] && [ $i -lt 2400 ]; do sleep 0.05; i=$((i + 1)); done
nkids=$(t_client list 2>/dev/null | grep -c 'cdsp-scenario2-start1-pt')
kill -KILL "$T_BROKER_PID"
wait "$T_BROKER_PID" 2>/dev/null
t_diag "killed the broker with $nkids of the 224 points submitted"
t_stop "$T_WORKER_PID"
t_ok "killed the broker mid-optimisation"
t_start_broker kill
t_check "the broker restarts on the same store" [ -n "$T_CLIENTS" ]
t_check "the optimisation was not finished at the kill" [ "$(t_state "$kid")" != done ]
t_start_workers kill 2
t_wait "$kid"
t_check "the resumed optimisation finishes" [ "$(t_state "$kid")" = done ]
t_client --json results "$kid" | jq -c '[.. | objects | select(.kind? == "cdsp")][0] | [.variables, .z, .iterations, .evaluations]' >"$T_DIR/resumed.txt"
t_check "the undisturbed answer has 224 evaluations" grep -q ',224]$' "$T_DIR/ref.txt"
t_check "it resumes to the same answer as the undisturbed run" t_same "$T_DIR/ref.txt" "$T_DIR/resumed.txt"
t_done
