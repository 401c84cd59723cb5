#!/bin/sh
# v2rows.sh - the stored results of studies flown with protocol version 3
# (workers generate their jobs' rows from the spec) equal those flown with
# protocol version 2 (the broker generated the rows and sent them), value
# for value: one study of every kind with rows (single, oa, mc with
# correlated inputs, lhs, qmc, taylor, sobol, robust) and of every model
# (lifesat, lifesat_edl, sumsq6, and the plug-in, lines and dakota models
# of conf/models). The references, tests/integration/data/v2rows/NAME.csv,
# are `tsimoa results ID --csv` of the version-2 programs (tsimoa 0.1.0,
# the commit before protocol version 3) for NAME.json, with the input
# columns left out (a broker regenerates those itself); numbers are
# compared as doubles, so a change of number formatting is no difference.
. tests/integration/reliability_lib.inc
r_need_server
data=tests/integration/data/v2rows
r_must "broker starts" r_start_broker v2rows --model-path conf/models
r_start_workers v2rows 2 --model-path conf/models
ids=""
for f in "$data"/*.json; do
    n=$(basename "$f" .json)
    id=$(r_submit "$f")
    r_must "$n submitted (id $id)" [ -n "$id" ]
    ids="$ids $n:$id"
done
for p in $ids; do
    n=${p%%:*} id=${p#*:}
    st=$(r_wait "$id" 300)
    r_rows "$id" "$R_DIR/$n.raw.csv"
    awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) keep[i] = ($i !~ /^in\./) }
             { o = ""; for (i = 1; i <= NF; i++) if (keep[i]) o = o (o == "" ? "" : ",") $i; print o }' \
        "$R_DIR/$n.raw.csv" >"$R_DIR/$n.csv"
    # same header, same rows; fields equal as text or as numbers
    diff=$(awk -F, 'NR == FNR { ref[FNR] = $0; nref = FNR; next }
        { if (FNR > nref) { print "row " FNR - 1 " is extra"; exit }
          m = split(ref[FNR], a, ",")
          if (m != NF) { print "line " FNR ": " NF " fields, reference " m; exit }
          for (i = 1; i <= NF; i++)
              if ($i != a[i] && (FNR == 1 || $i + 0 != a[i] + 0 || $i !~ /[0-9]/)) {
                  print "line " FNR " field " i ": " $i " vs reference " a[i]; exit } }
        END { if (FNR < nref) print FNR " lines, reference " nref }' "$data/$n.csv" "$R_DIR/$n.csv")
    r_check "$n ($st): the results equal protocol version 2's${diff:+: $diff}" \
        sh -c '[ "$1" = done ] && [ -z "$2" ]' sh "$st" "$diff"
done
r_stop "$R_WORKER_PID"
r_stop "$R_BROKER_PID"
[ "$R_FAILED" -eq 0 ]
