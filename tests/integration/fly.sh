#!/bin/sh
# fly.sh - `tsimoa fly`: the report's figures through the CLI, --json parsed
# with jq, every refusal with its exit status and message. TAP output.
set -u
bin=${TSIMOA_BIN:-bin}
tsimoa="$bin/tsimoa"
n=0
tmp=$(mktemp -d "${TMPDIR:-/tmp}/tsimoa-fly.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

ok() { n=$((n + 1)); echo "ok $n - $1"; }
notok() { n=$((n + 1)); echo "not ok $n - $1"; }
check() { # check "what" command...: passes when the command succeeds
    what=$1; shift
    if "$@"; then ok "$what"; else notok "$what"; fi
}

# jq_true FILE EXPR: EXPR evaluates to true on the JSON in FILE
jq_true() { [ "$(jq -r "$2" "$1" 2>/dev/null)" = true ]; }

# refuse "what" "message part" args...: exit 2, nothing on stdout, the
# message on stderr
refuse() {
    what=$1; msg=$2; shift 2
    "$tsimoa" fly "$@" >"$tmp/out" 2>"$tmp/err"
    rc=$?
    if [ "$rc" -eq 2 ] && [ ! -s "$tmp/out" ] && grep -qF -- "$msg" "$tmp/err"; then
        ok "refuses $what (exit 2: $msg)"
    else
        notok "refuses $what: exit $rc, stderr: $(cat "$tmp/err")"
    fi
}

# The nominal flight, Table 3.7.
"$tsimoa" fly --json >"$tmp/nom.json"
check "fly --json exits 0" [ $? -eq 0 ]
check "nominal --json is one object with status landed" \
    jq_true "$tmp/nom.json" '.status == "landed" and .model == "lifesat"'
check "nominal lands at 33.71 +- 0.02, longitude -106.65" \
    jq_true "$tmp/nom.json" '(.latitude - 33.71 | fabs) <= 0.02 and (.longitude + 106.65 | fabs) < 1e-6'
check "nominal flight time 302 +- 1 s, impact speed 112.8 within 2 %" \
    jq_true "$tmp/nom.json" '(.flight_time - 302 | fabs) <= 1 and ((.impact_speed - 112.8) / 112.8 | fabs) <= 0.02'
check "nominal J1 130.57 within 0.5 %, J2 92995.6 within 1 %" \
    jq_true "$tmp/nom.json" '((.peak_accel - 130.57) / 130.57 | fabs) <= 0.005 and ((.peak_dynamic_pressure - 92995.6) / 92995.6 | fabs) <= 0.01'
check "--json has every output and peak_g = peak_accel / g0" \
    jq_true "$tmp/nom.json" '([.latitude, .longitude, .flight_time, .impact_speed, .peak_accel, .peak_g, .peak_dynamic_pressure, .miss_distance_km, .in_target_area] | all(type == "number")) and ((.peak_g - .peak_accel / 9.81) | fabs) < 1e-9'
check "--json lists the inputs used" \
    jq_true "$tmp/nom.json" '.inputs.latitude == 44.3 and .inputs.mass == 1560 and .inputs.integrator == "paper" and .inputs.dt == 1 and .inputs.pos_x == null'

# Sec. 4.1, Tables 4.3-4.4.
"$tsimoa" fly --set latitude=43.0 --set velocity=9000 --set flight_path=-5.8 --json >"$tmp/s41.json"
check "Sec. 4.1 nominal: latitude 33.625 +- 0.01, J1 141.569 within 0.5 %, J2 100992.8 within 1 %" \
    jq_true "$tmp/s41.json" '(.latitude - 33.625 | fabs) <= 0.01 and ((.peak_accel - 141.569) / 141.569 | fabs) <= 0.005 and ((.peak_dynamic_pressure - 100992.8) / 100992.8 | fabs) <= 0.01 and .inputs.velocity == 9000'

# The same flight in Cartesian form (Table 4.2's state) lands the same.
"$tsimoa" fly --set pos_x=-1360387.4 --set pos_y=-4548858.3 --set pos_z=4427511.1 \
    --set vel_x=-1559.1 --set vel_y=-5213.2 --set vel_z=-7168.8 --json >"$tmp/cart.json"
check "a Cartesian initial state flies (near the Sec. 4.1 landing)" \
    jq_true "$tmp/cart.json" '.status == "landed" and (.latitude - 33.63 | fabs) < 0.05 and .inputs.pos_x == -1360387.4'

# Human output: aligned table with units.
"$tsimoa" fly >"$tmp/table"
check "human output names the status and integrator" grep -q '^lifesat: landed (paper integrator, dt 1 s)$' "$tmp/table"
check "human output has latitude with its unit" grep -Eq '^  latitude +33\.69[0-9]+ deg$' "$tmp/table"
check "human output has J2 in Pa" grep -Eq '^  peak_dynamic_pressure +92[0-9]+\.[0-9]+ Pa$' "$tmp/table"

# rk4 and --dt.
"$tsimoa" fly --integrator rk4 --dt 0.02 --json >"$tmp/rk4.json"
check "--integrator rk4 --dt 0.02 lands near the paper's point" \
    jq_true "$tmp/rk4.json" '.status == "landed" and .inputs.integrator == "rk4" and .inputs.dt == 0.02 and (.latitude - 33.698 | fabs) < 0.005'

# Not errors: skip-out and timeout report their status, exit 0.
"$tsimoa" fly --set flight_path=20 --json >"$tmp/skip.json"
rc=$?
check "a steep upward flight reports skipped_out and exits 0" \
    sh -c "[ $rc -eq 0 ] && [ \"\$(jq -r '.status + \" \" + (.latitude|tostring)' '$tmp/skip.json')\" = 'skipped_out null' ]"
"$tsimoa" fly --set max_time=50 --json >"$tmp/tmo.json"
rc=$?
check "a flight past max_time reports timeout and exits 0" \
    sh -c "[ $rc -eq 0 ] && jq -e '.status == \"timeout\" and .flight_time == 50' '$tmp/tmo.json' >/dev/null"

# The global --json and the --set=NAME=VALUE form.
"$tsimoa" --json fly --set=mass=1660 >"$tmp/g.json"
check "tsimoa --json fly --set=mass=1660 flies the heavier vehicle (shorter, farther south)" \
    sh -c "jq -e --slurpfile n '$tmp/nom.json' '.inputs.mass == 1660 and .flight_time < \$n[0].flight_time and .latitude < \$n[0].latitude' '$tmp/g.json' >/dev/null"

# The second model.
"$tsimoa" fly --model sumsq6 --set x1=1 --set x2=2 --set x6=-3 --json >"$tmp/sq.json"
check "--model sumsq6 flies F = 1 + 4 + 9" jq_true "$tmp/sq.json" '.f == 14 and .status == "ok" and .model == "sumsq6"'

# A normal flight with an output the model cannot produce fails as a study
# would record it (invalid_output, the same reason), exit 1: an infinity
# (sumsq6 at x1 = 1e200) and a value outside a manifest's declared range.
"$tsimoa" fly --model sumsq6 --set x1=1e200 --json >"$tmp/out" 2>"$tmp/err"
rc=$?
check "an infinite output: exit 1 and nothing on stdout (got $rc, $(cat "$tmp/out"))" \
    sh -c "[ $rc -eq 1 ] && [ ! -s '$tmp/out' ]"
check "... failed as invalid_output, naming the output ($(cat "$tmp/err"))" \
    grep -qx "tsimoa fly: model sumsq6 failed (invalid_output): output f is inf although the model reported a normal flight" "$tmp/err"
mkdir "$tmp/models"
cat >"$tmp/models/unit.json" <<'EOF'
{ "name": "unit", "inputs": [{"name": "x", "default": 0.5}],
  "outputs": [{"name": "y", "unit": "m", "range": [0, 1]}],
  "run": {"protocol": "lines", "command": ["sh", "-c", "while read x; do echo $x; done"],
          "timeout_ms": 30000} }
EOF
"$tsimoa" --model-path "$tmp/models" fly --model unit --set x=2 >"$tmp/out" 2>"$tmp/err"
rc=$?
check "an output outside its declared range: exit 1, invalid_output with the range ($(cat "$tmp/err"))" \
    sh -c "[ $rc -eq 1 ] && [ ! -s '$tmp/out' ] && grep -q 'failed (invalid_output): output y is 2, outside the range \[0, 1\] m the model declares' '$tmp/err'"
"$tsimoa" --model-path "$tmp/models" fly --model unit --json >"$tmp/out" 2>"$tmp/err"
rc=$?
check "... and one inside it flies (exit $rc)" sh -c "[ $rc -eq 0 ] && jq -e '.y == 0.5 and .status == \"ok\"' '$tmp/out' >/dev/null"

# A row that did not fly normally may give an infinite output: the table
# prints it as no value ("-"), as a study stores it and --json prints null.
cat >"$tmp/models/diverge.json" <<'EOF'
{ "name": "diverge", "inputs": [{"name": "x", "default": 1}],
  "outputs": [{"name": "y"}, {"name": "z"}], "statuses": ["ok", "diverged"],
  "run": {"protocol": "lines", "command": ["sh", "-c", "while read x; do echo inf 2 diverged; done"],
          "timeout_ms": 30000} }
EOF
"$tsimoa" --model-path "$tmp/models" fly --model diverge >"$tmp/out" 2>"$tmp/err"
rc=$?
check "a diverged row's infinite output is printed as no value in the table (exit $rc: $(tr '\n' '|' <"$tmp/out"))" \
    sh -c "[ $rc -eq 0 ] && grep -q '^diverge: diverged' '$tmp/out' && grep -Eq '^  y +-$' '$tmp/out' && grep -Eq '^  z +2\.000000$' '$tmp/out'"
"$tsimoa" --model-path "$tmp/models" fly --model diverge --json >"$tmp/out" 2>"$tmp/err"
rc=$?
check "... and as null in --json (exit $rc)" \
    sh -c "[ $rc -eq 0 ] && jq -e '.y == null and .z == 2 and .status == \"diverged\"' '$tmp/out' >/dev/null"

# --help lists every input with unit and default.
"$tsimoa" fly --help >"$tmp/help"
rc=$?
check "--help exits 0" [ $rc -eq 0 ]
check "--help lists every lifesat input" sh -c "for p in longitude latitude altitude velocity flight_path azimuth pos_x pos_y pos_z vel_x vel_y vel_z mass density drag ref_area scale_height earth_radius g0 integrator dt max_time; do grep -Eq \"^  \$p \" '$tmp/help' || exit 1; done"
check "--help gives unit and default (mass kg 1560)" grep -Eq '^  mass +kg +1560 ' "$tmp/help"
"$tsimoa" fly --model sumsq6 --help >"$tmp/help6"
check "--model sumsq6 --help lists x1..x6" grep -Eq '^  x6 ' "$tmp/help6"

# Refusals: exit 2 and a message naming the problem and the valid range.
refuse "an unknown name (listing the valid ones)" "unknown input 'speed' for model lifesat; valid names: longitude, latitude" --set speed=3
refuse "a malformed value" "mass takes a number in kg (got '12kg')" --set mass=12kg
refuse "NAME without =VALUE" "--set takes NAME=VALUE (got 'mass')" --set mass
refuse "a non-finite value" "velocity must be a finite number (got 'inf')" --set velocity=inf
refuse "a NaN" "mass must be a finite number (got 'nan')" --set mass=nan
refuse "mass <= 0" "mass must be > 0 kg (got 0)" --set mass=0
refuse "a negative density" "density must be >= 0 kg/m^3 (got -0.5)" --set density=-0.5
refuse "drag <= 0" "drag must be > 0 (got 0)" --set drag=0
refuse "|latitude| > 90" "latitude must be within -90..90 deg (got 95)" --set latitude=95
refuse "latitude < -90" "latitude must be within -90..90 deg (got -90.5)" --set latitude=-90.5
refuse "dt <= 0" "dt must be > 0 s (got 0)" --dt 0
refuse "a negative dt through --set" "dt must be > 0 s (got -1)" --set dt=-1
refuse "a dt past max_time (one step longer than the flight allowed)" "dt must be at most max_time (one step no longer than the whole flight allowed) (got 1e+308)" --dt 1e308
refuse "both spherical and Cartesian state" "give the initial state either spherically" \
    --set latitude=40 --set pos_x=1e7 --set pos_y=0 --set pos_z=0 --set vel_x=0 --set vel_y=0 --set vel_z=-7000
refuse "an incomplete Cartesian state" "needs all six of pos_x, pos_y, pos_z, vel_x, vel_y, vel_z (got 2 of them)" \
    --set pos_x=1e7 --set vel_z=-7000
refuse "an unknown integrator" "integrator must be one of paper, rk4 (got 'euler')" --integrator euler
refuse "an unknown model, with where plug-in models are found" "unknown model 'lifesat2'; models: lifesat sumsq6 lifesat_edl (a plug-in model's NAME.json is found on the model path" --model lifesat2
refuse "an input of another model" "unknown input 'x1' for model lifesat" --set x1=1
refuse "an unknown option" "unknown argument '--fast'" --fast
refuse "an option without its value" "--dt needs a value" --dt

echo "1..$n"
