#!/bin/sh
# design.sh - `tsimoa design` and `tsimoa samples` from the shell: the
# report's 1109, the catalogue, arrays as JSON, study rows, refusals with
# exit status 2. Run from the repository root with TSIMOA_BIN set.
set -u
bin=${TSIMOA_BIN:-build/rel/bin}
n=0
ok() { n=$((n + 1)); echo "ok $n - $1"; }
no() { n=$((n + 1)); echo "not ok $n - $1"; }
check() { if eval "$2"; then ok "$1"; else no "$1"; fi; }
tmp=$(mktemp -d "${TMPDIR:-/tmp}/tsimoa-design.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

out=$("$bin/tsimoa" samples --confidence 0.95 --reliability 0.9973)
check "samples --confidence 0.95 --reliability 0.9973 gives 1109" '[ "${out%% *}" = 1109 ]'
out=$("$bin/tsimoa" samples --confidence 0.95 --reliability 0.9973 --json)
check "samples --json" 'echo "$out" | grep -q "\"samples\":1109"'
check "samples --json gives the numbers as written (docs/DESIGNS.md)" 'echo "$out" | grep -q "\"confidence\":0.95,\"reliability\":0.9973,"'
out=$("$bin/tsimoa" samples --samples 1109 --reliability 0.9973)
check "samples --samples 1109 --reliability 0.9973 gives confidence 0.950131" 'echo "$out" | grep -q "^confidence 0.950131"'
out=$("$bin/tsimoa" samples --samples 1109 --confidence 0.95)
check "samples --samples 1109 --confidence 0.95 gives reliability 0.997302" 'echo "$out" | grep -q "^reliability 0.997302"'
"$bin/tsimoa" samples --confidence 1.5 --reliability 0.9 2>"$tmp/err"; rc=$?
check "samples refuses a confidence of 1.5 with status 2" '[ $rc -eq 2 ] && grep -q "strictly between 0 and 1" "$tmp/err"'
"$bin/tsimoa" samples --confidence 0.9 2>"$tmp/err"; rc=$?
check "samples with one value says to give two" '[ $rc -eq 2 ] && grep -q "give two of" "$tmp/err"'
"$bin/tsimoa" samples --samples 18446744073709551616 --confidence 0.9 >"$tmp/out" 2>"$tmp/err"; rc=$?
check "samples refuses a --samples past the largest it can count, status 2 (got $rc: $(cat "$tmp/out" "$tmp/err"))" \
    '[ $rc -eq 2 ] && [ ! -s "$tmp/out" ] && grep -q "samples takes a whole number from 1 to" "$tmp/err"'
out=$("$bin/tsimoa" samples --confidence 0.999999999999 --reliability 0.999999999999)
check "samples shows C and R as given in its formula ($out)" \
    'echo "$out" | grep -q "ln(1 - 0.999999999999) / ln(0.999999999999)"'
"$bin/tsimoa" samples --help >"$tmp/out"; rc=$?
check "samples --help to stdout, status 0" '[ $rc -eq 0 ] && grep -q "usage: tsimoa samples" "$tmp/out"'

"$bin/tsimoa" design L8 --csv --json >"$tmp/out" 2>"$tmp/err"; rc=$?
check "design refuses --csv with --json, status 2 (got $rc: $(cat "$tmp/err"))" \
    '[ $rc -eq 2 ] && [ ! -s "$tmp/out" ] && grep -q "design: --csv or --json, not both" "$tmp/err"'
"$bin/tsimoa" design --study conf/studies/sec41_oa1.json --first 18446744073709551616 >"$tmp/out" 2>"$tmp/err"; rc=$?
check "design --first past what it can count names the number given, status 2 ($(cat "$tmp/err"))" \
    '[ $rc -eq 2 ] && grep -q "first takes a whole number from 0 to 9223372036854775807 (got .18446744073709551616.)" "$tmp/err"'
"$bin/tsimoa" design --study conf/studies/sec41_oa1.json --count 99999999999999999999 >"$tmp/out" 2>"$tmp/err"; rc=$?
check "design --count past what it can count is refused, status 2 ($(cat "$tmp/err"))" \
    '[ $rc -eq 2 ] && [ ! -s "$tmp/out" ] && grep -q "count takes a whole number from 0 to" "$tmp/err"'
"$bin/tsimoa" design --list >"$tmp/list"; rc=$?
check "design --list lists 18 arrays" '[ $rc -eq 0 ] && [ $(grep -c "^L" "$tmp/list") -eq 18 ]'
check "design --list shows L36(2^3 3^13)" 'grep -q "L36(2^3 3^13)" "$tmp/list"'
out=$("$bin/tsimoa" design L27 --json)
check "design L27 --json" 'echo "$out" | grep -q "\"runs\":27,\"columns\":13" && echo "$out" | grep -q "\[3,3,3,3,3,3,3,3,3,3,3,3,3\]"'
out=$("$bin/tsimoa" design L8 --csv | sed -n 2p)
check "design L8 --csv first run" '[ "$out" = "1,1,1,1,1,1,1,1" ]'
"$bin/tsimoa" design L7 2>"$tmp/err"; rc=$?
check "design L7 is refused with the list, status 2" '[ $rc -eq 2 ] && grep -q "unknown array .L7. (known: L4" "$tmp/err"'

lines=$("$bin/tsimoa" design --study conf/studies/sec41_oa1.json --csv | wc -l)
check "design --study sec41_oa1 --csv prints 27 rows" '[ "$lines" -eq 28 ]'
out=$("$bin/tsimoa" design --study conf/studies/sec43_anova.json)
check "design --study shows the column map" 'echo "$out" | grep -q "density=1 mass=2 drag=3 velocity=4 flight_path=5 altitude=6 latitude=7 azimuth=8 longitude=9; unassigned: 10 11 12 13"'
"$bin/tsimoa" design --study conf/studies/sec42_compare.json --json >"$tmp/c.json"; rc=$?
check "design --study of a campaign lists its 20 children" '[ $rc -eq 0 ] && [ $(grep -o "\"group\"" "$tmp/c.json" | wc -l) -eq 20 ]'
all=0
for f in conf/studies/*.json; do
    # explore/optimize specs belong to the optimize issue's parser
    grep -q '"kind": *"\(explore\|optimize\)"' "$f" && continue
    # the example models' studies find them on the model path
    "$bin/tsimoa" --model-path conf/models design --study "$f" --count 3 >/dev/null 2>"$tmp/err" || { all=1; cat "$tmp/err"; }
done
check "design --study accepts every conf/studies file (but explore/optimize)" '[ $all -eq 0 ]'
printf '{"name":"bad","kind":"mc","factors":[{"name":"mass","dist":"normal","sigma":-1}],"design":{"samples":10}}' >"$tmp/bad.json"
"$bin/tsimoa" design --study "$tmp/bad.json" 2>"$tmp/err"; rc=$?
check "design --study refuses sigma -1 naming the field" '[ $rc -eq 2 ] && grep -q "factors\[0\].sigma must be a finite number > 0 (got -1)" "$tmp/err"'
printf '{"name":"ab\\u0000cd","kind":"single"}' >"$tmp/nul.json"
"$bin/tsimoa" design --study "$tmp/nul.json" 2>"$tmp/err"; rc=$?
check "design --study refuses a \\u0000 in the name, naming the field" '[ $rc -eq 2 ] && grep -q "name holds .u0000 (a NUL character, byte 11), which tsimoa cannot keep; remove it" "$tmp/err"'
printf '{"name":"ab\\\\u0000cd","kind":"single"}' >"$tmp/bs.json"
"$bin/tsimoa" design --study "$tmp/bs.json" >/dev/null 2>"$tmp/err"; rc=$?
check "design --study keeps an escaped backslash before u0000 as text" '[ $rc -eq 0 ]'
printf '{"name":"d","kind":"single","description":"caf\351"}' >"$tmp/latin1.json"
"$bin/tsimoa" design --study "$tmp/latin1.json" 2>"$tmp/err"; rc=$?
check "design --study refuses a spec saved as Latin-1, naming the field and the byte" '[ $rc -eq 2 ] && grep -q "description is not UTF-8 text (byte 0xe9 at byte 46): save the file as UTF-8" "$tmp/err"'
printf '{"name":"d\303\251","kind":"single","description":"caf\303\251"}' >"$tmp/utf8.json"
"$bin/tsimoa" design --study "$tmp/utf8.json" >/dev/null 2>"$tmp/err"; rc=$?
check "design --study takes UTF-8 text" '[ $rc -eq 0 ]'
printf '{"name":"d","kind":"single","description":{"text":"x"}}' >"$tmp/desc.json"
"$bin/tsimoa" design --study "$tmp/desc.json" 2>"$tmp/err"; rc=$?
check "design --study refuses a description that is not a string" '[ $rc -eq 2 ] && grep -q "description must be a string (free text about the study.*not an object" "$tmp/err"'
"$bin/tsimoa" design --study conf/studies/sec43_anova.json --first 27 >"$tmp/out" 2>"$tmp/err"; rc=$?
check "design --first past the last row, status 2 naming the range" '[ $rc -eq 2 ] && [ ! -s "$tmp/out" ] && grep -q "give --first 0..26" "$tmp/err"'
"$bin/tsimoa" design --study conf/studies/sec43_anova.json --first 26 --csv >"$tmp/out" 2>"$tmp/err"; rc=$?
check "design --first at the last row prints it" '[ $rc -eq 0 ] && [ $(wc -l <"$tmp/out") -eq 2 ]'
printf '{"name":"exact","kind":"oa","model":"sumsq6","design":{"array":"L9"},"factors":[{"name":"x1","levels":[0.1,0.30000000000000004,1e-320]}]}' >"$tmp/exact.json"
"$bin/tsimoa" design --study "$tmp/exact.json" --csv >"$tmp/out" 2>"$tmp/err"
check "design --csv prints every input exactly (shortest round-trip)" 'sed -n 2,4p "$tmp/out" | cut -d, -f2 | tr "\n" " " | grep -qx "0.1 0.30000000000000004 1e-320 "'
"$bin/tsimoa" design --study "$tmp/none.json" 2>"$tmp/err"; rc=$?
check "design --study of a missing file, status 2" '[ $rc -eq 2 ] && grep -q "cannot open" "$tmp/err"'
# A robust study's text rows show a control factor that is not also a
# noise factor (x2 here): it changes from one inner row to the next.
cat >"$tmp/robust.json" <<'JSONEOF'
{ "name": "inner-only", "kind": "robust", "model": "sumsq6",
  "inner": { "array": "L9", "columns": [1, 2], "factors": [
      { "name": "x1", "levels": [-1, 0, 1] }, { "name": "x2", "levels": [0.5, 1, 1.5] } ] },
  "factors": [ { "name": "x3", "dist": "uniform", "tolerance": 0.5 },
               { "name": "x1", "dist": "normal", "sigma": 0.1 } ],
  "design": { "array": "L9" } }
JSONEOF
"$bin/tsimoa" design --study "$tmp/robust.json" --first 9 --count 1 >"$tmp/out" 2>"$tmp/err"; rc=$?
check "design --study of a robust study shows its inner-only control factor ($(tail -2 "$tmp/out" | tr -s " " | tr "\n" "|"))" \
    '[ $rc -eq 0 ] && tail -2 "$tmp/out" | tr -s " " | tr "\n" "|" | grep -qx " row inner outer x2 x3 x1| 9 2 1 1 -0.5 -1.1224745|"'
out=$("$bin/tsimoa" design --study conf/studies/nominal.json | head -1)
check "design --study of a one-row study says 1 row ($out)" \
    'echo "$out" | grep -q "kind single, model lifesat, 1 row$"'
# explore and optimize have no rows of their own: design --study says so
# and shows the points, not "--first 0 is past the study's last row"
"$bin/tsimoa" design --study conf/studies/explore-velocity-flightpath.json >"$tmp/out" 2>"$tmp/err"; rc=$?
check "design --study of an explore study shows its 200 points ($(head -2 "$tmp/out" | tr "\n" "|") $(cat "$tmp/err"))" \
    '[ $rc -eq 0 ] && grep -q "kind explore, model lifesat, no rows of its own: each design point flies as an L27 oa study" "$tmp/out" && grep -q "^200 points (5400 rows)" "$tmp/out" && tail -1 "$tmp/out" | tr -s " " | grep -qx " 200 10200 -5.5"'
"$bin/tsimoa" design --study conf/studies/cdsp-scenario1-start1.json >"$tmp/out" 2>"$tmp/err"; rc=$?
check "design --study of an optimize study shows its variables and start ($(cat "$tmp/err"))" \
    '[ $rc -eq 0 ] && grep -q "kind optimize, model lifesat, no rows of its own" "$tmp/out" && tail -3 "$tmp/out" | tr -s " " | tr "\n" "|" | grep -qx "velocity 9800 10200 9950|mass 1400 1800 1750|flight_path -6.2 -5.5 -5.9|"'
"$bin/tsimoa" design --study conf/studies/cdsp-scenario1-start1.json --csv >"$tmp/out" 2>"$tmp/err"; rc=$?
check "design --study --csv of an optimize study says it has no rows, status 2 ($(cat "$tmp/err"))" \
    '[ $rc -eq 2 ] && [ ! -s "$tmp/out" ] && grep -q "has no rows of its own: --csv and --json print rows; leave them out to see its points" "$tmp/err"'
echo "1..$n"
