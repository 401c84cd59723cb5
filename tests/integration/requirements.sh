#!/bin/sh
# requirements.sh - a study's own requirements, reliability and targets
# through a real broker and two workers: a sumsq6 Monte Carlo study with
# a bound and a target (the share of rows meeting it recomputed here from
# the CSV rows), a lifesat study with a moved box and target (the report
# and the footprint plot draw that box), a scatter plot of two outputs
# with the bounds on them; and the failure reason of every failed row in
# `results --rows` and `--csv`.
. "$(dirname "$0")/worker_lib.inc"

t_start_broker rq
t_check "the broker is up" [ -n "$T_CLIENTS" ]
t_start_workers rq 2

png_ok() { [ -s "$1" ] && [ "$(head -c 4 "$1" | od -An -c | tr -d ' ')" = '211PNG' ]; }
svg_ok() { [ -s "$1" ] && grep -q '<svg' "$1"; }
# csv_col FILE NAME: the 1-based column of NAME in the CSV header
csv_col() { head -n 1 "$1" | tr ',' '\n' | grep -nx "$2" | cut -d: -f1; }

# --- a model that is not lifesat: bounds, reliability, target ----------
cat >"$T_DIR/fx.json" <<'SPEC'
{ "name": "it-req-fx", "kind": "mc", "model": "sumsq6",
  "factors": [ { "name": "x1", "dist": "normal", "sigma": 1 },
               { "name": "x2", "dist": "normal", "sigma": 1 },
               { "name": "x3", "dist": "uniform", "tolerance": 2 } ],
  "design": { "samples": 3000, "seed": 11 },
  "requirements": [ { "output": "f", "min": 0.25, "max": 4 } ],
  "reliability": 0.6,
  "target": { "f": 1.5 } }
SPEC
fx=$(t_submit "$T_DIR/fx.json")
t_need "$fx" "the sumsq6 study with requirements is accepted (see the broker log)"
t_wait "$fx"
t_check "the sumsq6 study is done" [ "$(t_state "$fx")" = done ]
t_client results "$fx" >"$T_DIR/fx.txt"
t_check "its report has the reliability of its own requirement" \
    grep -q "0.25 <= f <= 4" "$T_DIR/fx.txt"
t_check "and the miss from its target" grep -q "Miss from the targets" "$T_DIR/fx.txt"
t_client results "$fx" --csv >"$T_DIR/fx.csv"
fcol=$(csv_col "$T_DIR/fx.csv" f)
want=$(awk -F, -v c="$fcol" 'NR > 1 && $2 == "ok" && $c >= 0.25 && $c <= 4 { k++ } END { print k + 0 }' "$T_DIR/fx.csv")
got=$(sed -n 's/^ *\([0-9]*\) of 3000 meet all:.*/\1/p' "$T_DIR/fx.txt")
t_check "the share meeting it is the rows' own count ($got = $want of 3000)" \
    [ -n "$want" -a "$want" = "$got" -a "$want" -gt 0 -a "$want" -lt 3000 ]
t_check "and the verdict against 60 % is given" grep -q "requirement 60.00 %: met" "$T_DIR/fx.txt"
t_client plot "$fx" --scatter f f -o "$T_DIR/fx.png" >/dev/null
t_check "a scatter plot of a sumsq6 output is a PNG" png_ok "$T_DIR/fx.png"

# --- lifesat aimed at another site -------------------------------------
t_spec_mc "$T_DIR/ls.json" it-req-ls 400 3
# a box and a target of its own (a site 0.1 deg north of the report's)
sed 's/^  "responses"/  "requirements": [ { "output": "latitude", "min": 33.5, "max": 33.9 },\
                    { "output": "longitude", "min": -106.75, "max": -106.5 },\
                    { "output": "peak_accel", "max": 200 } ],\
  "reliability": 0.9, "target": { "latitude": 33.7, "longitude": -106.6 },\
  "responses"/' "$T_DIR/ls.json" >"$T_DIR/ls2.json"
ls=$(t_submit "$T_DIR/ls2.json")
t_need "$ls" "the lifesat study with a moved box is accepted (see the broker log)"
t_wait "$ls"
t_check "the lifesat study is done" [ "$(t_state "$ls")" = done ]
t_client results "$ls" >"$T_DIR/ls.txt"
t_check "the footprint is about the study's target" \
    grep -q "km east and north of the target 33.7000, -106.6000 deg" "$T_DIR/ls.txt"
t_check "the reliability is of its three requirements" \
    grep -q "peak_accel <= 200" "$T_DIR/ls.txt"
t_check "against its own 90 %" grep -q "requirement 90.00 %" "$T_DIR/ls.txt"
t_client results "$ls" --csv >"$T_DIR/ls.csv"
la=$(csv_col "$T_DIR/ls.csv" latitude)
lo=$(csv_col "$T_DIR/ls.csv" longitude)
pa=$(csv_col "$T_DIR/ls.csv" peak_accel)
want=$(awk -F, -v a="$la" -v o="$lo" -v p="$pa" 'NR > 1 && $2 == "ok" && $a >= 33.5 && $a <= 33.9 &&
       $o >= -106.75 && $o <= -106.5 && $p <= 200 { k++ } END { print k + 0 }' "$T_DIR/ls.csv")
got=$(sed -n 's/^ *\([0-9]*\) of 400 meet all:.*/\1/p' "$T_DIR/ls.txt")
t_check "the share meeting them is the rows' own count ($got = $want of 400)" \
    [ -n "$want" -a "$want" = "$got" ]
t_client plot "$ls" --footprint -o "$T_DIR/ls.svg" >/dev/null
t_check "the footprint SVG is drawn" svg_ok "$T_DIR/ls.svg"
t_check "it draws the study's box, not the report's" \
    grep -q "impact area (lat 33.50..33.90, lon -106.75..-106.50)" "$T_DIR/ls.svg"
t_check "and the study's target" grep -q "target (33.70, -106.60)" "$T_DIR/ls.svg"
t_client plot "$ls" --footprint -o "$T_DIR/ls.png" >/dev/null
t_check "the footprint PNG is drawn" png_ok "$T_DIR/ls.png"
t_client plot "$ls" --scatter peak_accel latitude -o "$T_DIR/sc.svg" >/dev/null
t_check "a scatter of two outputs draws the bounds on them" \
    grep -q "requirements: peak_accel &lt;= 200, 33.5 &lt;= latitude &lt;= 33.9" "$T_DIR/sc.svg"
t_client plot "$ls" --scatter peak_accel latitude -o "$T_DIR/sc.png" >/dev/null
t_check "the scatter PNG is drawn" png_ok "$T_DIR/sc.png"
t_client plot "$ls" --scatter peak_accel 2>"$T_DIR/err"
t_check "--scatter without two outputs is a usage error" grep -q "takes two outputs" "$T_DIR/err"
t_client plot "$ls" --scatter peak_accel nonesuch -o "$T_DIR/x.png" 2>"$T_DIR/err"
t_check "an unknown output is named" grep -q "no output 'nonesuch'" "$T_DIR/err"

# the default study keeps the report's box
ld=$(t_submit "$T_DIR/ls.json")
t_need "$ld" "the default lifesat study is accepted"
t_wait "$ld"
t_client results "$ld" >"$T_DIR/ld.txt"
t_check "without requirements lifesat has the report's box and 99.73 %" \
    grep -q "Landing-area reliability (latitude 33.4 .. 33.8 deg, longitude -106.7 .. -106.55 deg)" "$T_DIR/ld.txt"
t_check "and target" grep -q "of the target 33.6000, -106.6500 deg" "$T_DIR/ld.txt"
t_client plot "$ld" --footprint -o "$T_DIR/ld.svg" >/dev/null
t_check "its footprint draws the report's box" \
    grep -q "impact area (lat 33.40..33.80, lon -106.70..-106.55)" "$T_DIR/ld.svg"

# --- the reason of every failed row ------------------------------------
# mass 1560 +- 2000 kg: about one row in nine has a negative mass, which
# the model's check refuses row by row
sed 's/"name": "mass", "dist": "uniform", "tolerance_pct": 5/"name": "mass", "dist": "uniform", "tolerance": 2000/' \
    "$T_DIR/ls.json" | sed 's/"it-req-ls"/"it-req-fail"/' >"$T_DIR/fail.json"
fl=$(t_submit "$T_DIR/fail.json")
t_need "$fl" "the study with failing rows is accepted"
t_wait "$fl"
nfail=$(t_field "$fl" rows_failed)
t_check "some rows failed ($nfail of 400)" sh -c "[ -n '$nfail' ] && [ '$nfail' -gt 0 ] && [ '$nfail' -lt 400 ]"
t_client results "$fl" --csv >"$T_DIR/fail.csv"
t_check "every failed row has its reason in the CSV" \
    [ "$(grep -c '^[0-9]*,invalid_input,mass must be > 0 kg (got -' "$T_DIR/fail.csv")" -eq "$nfail" ]
t_client results "$fl" --rows >"$T_DIR/fail.txt"
t_check "and in results --rows" \
    [ "$(grep -c 'invalid_input .* mass must be > 0 kg (got -' "$T_DIR/fail.txt")" -eq "$nfail" ]

t_done
