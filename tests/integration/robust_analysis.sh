#!/bin/sh
# robust_analysis.sh - a robust study through a broker and two workers with
# an interaction of two control factors on the inner L8 and the
# probability-weighted mean over the outer L9 (skewed noise laws): the
# ANOVA of each characteristic has the interaction row, and each inner
# row's weighted mean equals the exact E[f | control levels] of sumsq6:
# x1^2 + x2^2 + E[x3^2] + E[x4^2], E = 3 (gamma 3, 0.5) + 4 Gamma(7/3)
# (Weibull 1.5, 2; Gamma(7/3) = 1.190639348758999), which the 3-point
# rule integrates exactly.
. "$(dirname "$0")/worker_lib.inc"

t_start_broker ra
t_check "the broker is up" [ -n "$T_CLIENTS" ]
t_start_workers ra 2
cat >"$T_DIR/rob.json" <<'SPEC'
{ "name": "it-robust-ax", "kind": "robust", "model": "sumsq6",
  "inner": { "array": "L8", "columns": [1, 2], "factors": [
    { "name": "x1", "levels": [0, 1] }, { "name": "x2", "levels": [0, 2] } ] },
  "factors": [ { "name": "x3", "dist": "gamma", "shape": 3, "scale": 0.5 },
               { "name": "x4", "dist": "weibull", "shape": 1.5, "scale": 2 } ],
  "design": { "array": "L9" },
  "analysis": { "interactions": [["x1", "x2"]], "weighted_mean": true,
                "sn": [ { "type": "smaller" } ] } }
SPEC
id=$(t_submit "$T_DIR/rob.json")
t_need "$id" "the robust study is accepted (see the broker log)"
t_wait "$id"
t_check "the robust study is done" [ "$(t_state "$id")" = done ]
t_client results "$id" >"$T_DIR/r.txt"
t_client --json results "$id" >"$T_DIR/r.json"
t_check "results show the interaction in the robust ANOVA" grep -q "^x1 x x2: " "$T_DIR/r.txt"
t_check "every characteristic's ANOVA has it (mean, sd, SN)" \
    [ "$(jq '[.tables.sections[] | select(.kind == "robust") | .tables[].anova.factors[] | select(.name == "x1 x x2")] | length' "$T_DIR/r.json")" = 3 ]
t_check "results show the weighted mean at each inner row" \
    grep -q "Probability-weighted mean of f at each inner row" "$T_DIR/r.txt"
# inner row r's levels: L8 columns 1 and 2 (x1 = 0 0 0 0 1 1 1 1, x2 = 0 0 2 2 0 0 2 2)
ok=$(jq -r '[.tables.sections[] | select(.kind == "weighted_mean") | .rows[] | .mean] | @tsv' "$T_DIR/r.json" |
    awk '{ e = 3 + 4 * 1.190639348758999; split("0 0 0 0 1 1 1 1", a, " "); split("0 0 2 2 0 0 2 2", b, " ")
           if (NF != 8) { print "rows " NF; exit }
           for (i = 1; i <= NF; i++) { x = a[i] * a[i] + b[i] * b[i] + e; d = $i - x; if (d < 0) d = -d
             if (d > 1e-9 * x) { print "row " i ": " $i " against " x; exit } }
           print "ok" }')
t_check "each inner row's weighted mean is the exact E[f] ($ok)" [ "$ok" = ok ]
t_done
