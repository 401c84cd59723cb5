#!/bin/sh
# exact_answers.sh - sobol, taylor and optimize studies of a linear model
# (a Python lines program: y = x1 + 2 x2 + 3 x3, f = x1 + x2, g = x1 - x2)
# through a broker and a worker host, against answers worked out by hand:
#
# - Sobol, x1, x2 uniform on [0, 1], x3 normal sigma 0.5: V = 1/12 + 4/12 +
#   9/4 = 8/3, S_i = ST_i = 1/32, 1/8, 27/32; each in its bootstrap interval,
#   every estimate within 0.03 of it, and V within 1 %;
# - Taylor (Eq. 2.9) at sigmas 0.3, 0.5, 0.5: variance 0.09 + 1 + 2.25 = 3.34
#   (exact for a linear model, to round-off);
# - goal programming, 0 <= x1, x2 <= 10, goals f = 12 and g = 10 (scaled by
#   their targets): f first gives x = (10, 2), g = 8, d-(g) = 0.2; g first
#   gives x = (10, 0), f = 10, d-(f) = 1/6;
# - an SN ratio of f, which the noise x3 does not move, with f on the
#   target: unbounded. An exploration shows it "-" with that reason (not
#   "its rows failed"); an optimisation starting there fails naming the
#   response and the cause.
. "$(dirname "$0")/worker_lib.inc"

PY=python3
M="$T_DIR/models"
mkdir -p "$M"
cat >"$M/lin3.py" <<'PYEOF'
import sys
for line in sys.stdin:
    x1, x2, x3 = map(float, line.split())
    print(repr(x1 + 2 * x2 + 3 * x3), repr(x1 + x2), repr(x1 - x2), flush=True)
PYEOF
cat >"$M/lin3.json" <<'EOF'
{ "name": "lin3", "help": "y = x1 + 2 x2 + 3 x3, f = x1 + x2, g = x1 - x2",
  "inputs": [ { "name": "x1", "default": 0 }, { "name": "x2", "default": 0 }, { "name": "x3", "default": 0 } ],
  "outputs": [ { "name": "y" }, { "name": "f" }, { "name": "g" } ],
  "run": { "protocol": "lines", "command": ["python3", "lin3.py"], "timeout_ms": 30000 } }
EOF
cat >"$T_DIR/sobol.json" <<'EOF'
{ "name": "it-exact-sobol", "kind": "sobol", "model": "lin3",
  "factors": [ { "name": "x1", "dist": "uniform", "lo": 0, "hi": 1 },
               { "name": "x2", "dist": "uniform", "lo": 0, "hi": 1 },
               { "name": "x3", "dist": "normal", "mean": 0, "sigma": 0.5 } ],
  "design": { "samples": 4000, "seed": 3 }, "responses": [ "y" ] }
EOF
cat >"$T_DIR/taylor.json" <<'EOF'
{ "name": "it-exact-taylor", "kind": "taylor", "model": "lin3",
  "factors": [ { "name": "x1", "dist": "normal", "mean": 1, "sigma": 0.3 },
               { "name": "x2", "dist": "normal", "mean": 2, "sigma": 0.5 },
               { "name": "x3", "dist": "normal", "mean": 0, "sigma": 0.5 } ],
  "responses": [ "y" ] }
EOF
for order in fg gf; do
    if [ $order = fg ]; then P='[["gf"], ["gg"]]'; else P='[["gg"], ["gf"]]'; fi
    cat >"$T_DIR/opt_$order.json" <<EOF
{ "kind": "optimize", "name": "it-exact-gp-$order", "model": "lin3", "nominal": { "x3": 0 },
  "noise": [ { "name": "x3", "dist": "normal", "sigma": 0.1, "column": 1 } ],
  "responses": [ { "name": "mf", "output": "f", "stat": "mean" },
                 { "name": "mg", "output": "g", "stat": "mean" } ],
  "variables": [ { "name": "x1", "lo": 0, "hi": 10, "start": 5 },
                 { "name": "x2", "lo": 0, "hi": 10, "start": 5 } ],
  "goals": [ { "name": "gf", "response": "mf", "target": 12 },
             { "name": "gg", "response": "mg", "target": 10 } ],
  "priorities": $P }
EOF
done

cat >"$T_DIR/explore_sn.json" <<'EOF'
{ "kind": "explore", "name": "it-exact-explore-sn", "model": "lin3", "nominal": { "x2": 0, "x3": 0 },
  "noise": [ { "name": "x3", "dist": "normal", "sigma": 0.1, "column": 1 } ],
  "factors": [ { "name": "x1", "lo": 5, "hi": 6, "count": 2 } ],
  "responses": [ { "name": "snf", "output": "f", "stat": "sn", "target": 5 },
                 { "name": "my", "output": "y", "stat": "mean" } ] }
EOF
cat >"$T_DIR/opt_sn.json" <<'EOF'
{ "kind": "optimize", "name": "it-exact-gp-sn", "model": "lin3", "nominal": { "x3": 0 },
  "noise": [ { "name": "x3", "dist": "normal", "sigma": 0.1, "column": 1 } ],
  "responses": [ { "name": "snf", "output": "f", "stat": "sn", "target": 10 } ],
  "variables": [ { "name": "x1", "lo": 0, "hi": 10, "start": 5 },
                 { "name": "x2", "lo": 0, "hi": 10, "start": 5 } ],
  "goals": [ { "name": "gsn", "response": "snf", "target": 30 } ],
  "priorities": [ "gsn" ] }
EOF

t_start_broker ex --model-path "$M" || { t_fail "the broker starts"; t_done; exit 1; }
t_start_workers w 2 --model-path "$M"

for s in sobol taylor opt_fg opt_gf; do
    id=$(t_submit "$T_DIR/$s.json")
    t_need "$id" "the $s study is accepted"
    t_wait "$id"
    t_check "the $s study is done" [ "$(t_state "$id")" = done ]
    t_client results "$id" --json >"$T_DIR/$s.out.json"
done

t_check "sobol: S1 = ST = 1/32, 1/8, 27/32 in their intervals, V = 8/3" \
    $PY - "$T_DIR/sobol.out.json" <<'PYEOF'
import json, sys
sec = [s for s in json.load(open(sys.argv[1]))["tables"]["sections"] if s.get("kind") == "sobol"][0]
exact = [1 / 32, 4 / 32, 27 / 32]
assert abs(sec["var"] / (8 / 3) - 1) < 0.01, sec["var"]
for f, e in zip(sec["factors"], exact):
    print("# %s S1 %.4f [%.4f, %.4f] ST %.4f [%.4f, %.4f] exact %.4f" % (
        f["name"], f["s1"], f["s1_lo"], f["s1_hi"], f["st"], f["st_lo"], f["st_hi"], e))
    assert f["s1_lo"] <= e <= f["s1_hi"] and f["st_lo"] <= e <= f["st_hi"], f
    assert abs(f["s1"] - e) < 0.03 and abs(f["st"] - e) < 0.03, f
PYEOF
t_check "taylor: variance 3.34, derivatives 1, 2, 3" $PY - "$T_DIR/taylor.out.json" <<'PYEOF'
import json, sys
sec = [s for s in json.load(open(sys.argv[1]))["tables"]["sections"] if s.get("kind") == "taylor"][0]
assert abs(sec["var"] - 3.34) < 1e-9 and abs(sec["y0"] - 5) < 1e-12, sec
assert [round(f["deriv"], 9) for f in sec["factors"]] == [1, 2, 3], sec["factors"]
PYEOF
# the answer of each priority order: variables, d- of the goals, levels z
cat >"$T_DIR/gp.py" <<'PYEOF'
import json, sys
a = json.load(open(sys.argv[1]))["tables"]["items"][0]
want = json.loads(sys.argv[2])
got = {"x": [v["value"] for v in a["variables"]], "d_minus": [g["d_minus"] for g in a["goals"]],
       "d_plus": [g["d_plus"] for g in a["goals"]], "z": a["z"]}
print("# %s: %s (%s)" % (sys.argv[1].split("/")[-1], json.dumps(got), a["stopped"]))
assert a["kind"] == "cdsp" and a["complete"], a
for k, v in want.items():
    assert len(got[k]) == len(v) and all(abs(g - e) < 1e-6 for g, e in zip(got[k], v)), (k, got[k], v)
PYEOF
t_check "goal programming, f first: x = (10, 2), d- = (0, 0.2), z = (0, 0.2)" \
    $PY "$T_DIR/gp.py" "$T_DIR/opt_fg.out.json" \
    '{"x": [10, 2], "d_minus": [0, 0.2], "d_plus": [0, 0], "z": [0, 0.2]}'
t_check "goal programming, g first: x = (10, 0), d- = (1/6, 0), z = (0, 1/6)" \
    $PY "$T_DIR/gp.py" "$T_DIR/opt_gf.out.json" \
    '{"x": [10, 0], "d_minus": [0.16666666666666666, 0], "d_plus": [0, 0], "z": [0, 0.16666666666666666]}'

id=$(t_submit "$T_DIR/explore_sn.json")
t_need "$id" "the exploration with an SN response is accepted"
t_wait "$id"
t_client results "$id" >"$T_DIR/explore_sn.txt"
t_client results "$id" --json >"$T_DIR/explore_sn.out.json"
t_check "explore: the unbounded SN is '-' with its reason, not 'rows failed'" \
    sh -c "grep -q 'Note: 1 of 2 points have an unbounded SN ratio' '$T_DIR/explore_sn.txt' &&
           ! grep -q 'lack a response' '$T_DIR/explore_sn.txt' && ! grep -q inf '$T_DIR/explore_sn.txt'"
t_check "explore: the JSON gives null and the reason in why" $PY - "$T_DIR/explore_sn.out.json" <<'PYEOF'
import json, sys
e = [s for s in json.load(open(sys.argv[1]))["tables"]["items"] if s.get("kind") == "explore"][0]
p1, p2 = e["points"]
assert p1["r"][0] is None and p1["why"][0].startswith("the SN ratio is unbounded"), p1
assert abs(p1["r"][1] - 5) < 1e-12 and p1["why"][1] is None, p1
assert p2["r"][0] is not None and "why" not in p2, p2
PYEOF
id=$(t_submit "$T_DIR/opt_sn.json")
t_need "$id" "the optimisation of an unbounded SN is accepted"
t_wait "$id"
t_client status "$id" >"$T_DIR/opt_sn.status" 2>&1
t_check "optimize: it fails naming the infinite response and why" \
    sh -c "[ '$(t_state "$id")' = failed ] && grep -q \"response 'snf' is infinite: an SN ratio is unbounded\" '$T_DIR/opt_sn.status'"
t_done
