#!/bin/sh
# client_options.sh - every numeric option of tsimoa takes its number as a
# study id is taken: the number alone. ' 5' (strtol and strtod skip a
# leading space) is refused like '5 ' and like the id ' 1', exit 2 with the
# option's message naming the value; the bare number still works. No broker
# is needed: each is refused before any network.
. "$(dirname "$0")/worker_lib.inc"

B="$TSIMOA_BIN/tsimoa"
nobody=tcp://127.0.0.1:1
T=conf/examples/table25.csv
S=conf/studies/sec41_oa1.json

# s_refused WHAT MESSAGE ARGS...: exit 2, MESSAGE (fixed text) on stderr,
# nothing on stdout
s_refused() {
    _w=$1; _m=$2; shift 2
    "$B" --broker "$nobody" "$@" >"$T_DIR/out" 2>"$T_DIR/err"
    _rc=$?
    if [ $_rc -eq 2 ] && grep -qF -- "$_m" "$T_DIR/err" && [ ! -s "$T_DIR/out" ]; then
        t_ok "$_w is refused (exit 2)"
    else
        t_fail "$_w: exit $_rc, stderr: $(head -c 300 "$T_DIR/err")"
    fi
}

s_refused "the study id ' 1'" "' 1' is not a study id" status " 1"
for v in " 5" "5 " "	5"; do
    s_refused "--timeout '$v'" "--timeout takes milliseconds, 1 to 3600000 (got '$v')" --timeout "$v" ping
done
s_refused "--alpha ' 0.1'" "--alpha takes a significance level in (0, 1), e.g. 0.05 (got ' 0.1')" \
    analyze $T --factor A=A --response y --alpha " 0.1"
printf 'A,B,y1,y2\n1,1,1,1.2\n1,2,2,2.4\n2,1,3,3.1\n2,2,4,4.5\n' >"$T_DIR/rob.csv"
s_refused "--target ' 3'" "--target takes a finite number (got ' 3')" \
    analyze "$T_DIR/rob.csv" --factor A=A --factor B=B --response y1,y2 --target " 3"
s_refused "--predict '2, 1'" "'2, 1' must list one level code" \
    analyze "$T_DIR/rob.csv" --factor A=A --factor B=B --response y1,y2 --predict "2, 1"
s_refused "--sn 'ntb: 20'" "SN target ' 20' is not a finite number" \
    analyze $T --factor A=A --response y --sn "ntb: 20"
s_refused "--design with --factor 'A= 1'" "factor 'A' is mapped to column ' 1'" \
    analyze $T --design L8 --factor "A= 1" --response y
s_refused "design --first ' 1'" "--first takes a whole number from 0 to" design --study $S --first " 1"
s_refused "design --count ' 3'" "(got ' 3')" design --study $S --count " 3"
s_refused "samples --samples ' 1109'" "--samples takes a whole number from 1 to" \
    samples --samples " 1109" --confidence 0.95
s_refused "samples --confidence ' 0.95'" "--confidence takes a probability strictly between 0 and 1, e.g. 0.95 (got ' 0.95')" \
    samples --confidence " 0.95" --reliability 0.9973
s_refused "plot --bins ' 5'" "--bins takes 1 to 1000 (got ' 5')" \
    plot 1 --histogram peak_accel --bins " 5" -o "$T_DIR/h.svg"
s_refused "fly --set 'mass= 1560'" "mass takes a number in kg (got ' 1560')" fly --set "mass= 1560"
s_refused "fly --dt ' 0.5'" "dt takes a number in s (got ' 0.5')" fly --dt " 0.5"

# the bare numbers are taken
"$B" --timeout 5 samples --confidence 0.95 --reliability 0.9973 >"$T_DIR/out" 2>&1
rc=$?
t_check "--timeout 5, --confidence 0.95 as given: exit $rc, 1109 samples" \
    sh -c "[ $rc -eq 0 ] && grep -q '^1109' '$T_DIR/out'"
"$B" analyze $T --factor A=A --factor B=B --response y --alpha 0.1 --sn ntb:20 >"$T_DIR/out" 2>&1
rc=$?
t_check "--alpha 0.1 --sn ntb:20 as given: exit $rc" [ $rc -eq 0 ]
"$B" analyze "$T_DIR/rob.csv" --factor A=A --factor B=B --response y1,y2 --predict 2,1 >"$T_DIR/out" 2>&1
rc=$?
t_check "--predict 2,1 as given: exit $rc" [ $rc -eq 0 ]
"$B" analyze $T --design L8 --factor A=1 --response y >"$T_DIR/out" 2>&1
rc=$?
t_check "--design L8 --factor A=1 as given: exit $rc" [ $rc -eq 0 ]
"$B" design --study $S --first 1 --count 3 --csv >"$T_DIR/out" 2>&1
rc=$?
t_check "design --first 1 --count 3: exit $rc, a header and 3 rows" \
    sh -c "[ $rc -eq 0 ] && [ \$(wc -l <'$T_DIR/out') -eq 4 ]"
"$B" fly --set mass=1560 --dt 0.5 >"$T_DIR/out" 2>&1
rc=$?
t_check "fly --set mass=1560 --dt 0.5: exit $rc" [ $rc -eq 0 ]
t_done
