#!/bin/sh
# integrity_ranges.sh - outputs a model cannot produce are failed rows, not
# results: a manifest model declares "range": [0, 1] for its output y; a
# program that answers y = x for x uniform on [-1, 1] (as a broken or
# lying model might) has every row with y < 0 recorded as failed
# (invalid_output, the reason naming the output, the value and the range)
# and every row inside it as ok; the same program under a manifest without
# the range has every row ok (so the check is the range's, not NaN's); and
# a manifest whose range is malformed is left out with the file named.
. tests/integration/reliability_lib.inc
r_need_server
command -v python3 >/dev/null 2>&1 || r_skip_all "python3 is not installed"
md=$R_DIR/models
mkdir -p "$md"
cat >"$md/echo.py" <<'PY'
import sys
for line in sys.stdin:
    x = float(line.split()[0])
    sys.stdout.write("%r %r\n" % (x, x * x))
    sys.stdout.flush()
PY
for m in ranged plain; do
    range=
    [ $m = ranged ] && range=', "range": [0, 1]'
    cat >"$md/$m.json" <<JSON
{
  "name": "$m",
  "help": "y = x, z = x^2 (a test of declared output ranges)",
  "inputs": [ { "name": "x", "unit": "", "default": 0, "min": -1, "max": 1 } ],
  "outputs": [ { "name": "y", "unit": ""$range }, { "name": "z", "unit": "" } ],
  "run": { "protocol": "lines", "command": ["python3", "echo.py"], "timeout_ms": 30000 }
}
JSON
done
cat >"$md/broken.json" <<'JSON'
{ "name": "broken", "inputs": [ { "name": "x", "default": 0 } ],
  "outputs": [ { "name": "y", "range": [1, 0] } ],
  "run": { "protocol": "lines", "command": ["python3", "echo.py"] } }
JSON
for m in ranged plain; do
    cat >"$R_DIR/$m.json" <<JSON
{ "name": "$m", "kind": "mc", "model": "$m",
  "factors": [ { "name": "x", "dist": "uniform", "lo": -1, "hi": 1 } ],
  "design": { "samples": 200, "seed": 3 }, "responses": [ "y", "z" ] }
JSON
done

r_must "broker starts with the test models" r_start_broker ranges --model-path "$md"
log=$R_DIR/ranges-broker.log
r_check "the manifest with an empty range is left out, naming the file and the range" \
    grep -q "broken.json.*'range' \[1, 0\] of output 'y' is empty" "$log"
r_start_workers ranges 1 --model-path "$md"
for m in ranged plain; do
    id=$(r_submit "$R_DIR/$m.json")
    st=$(r_wait "$id" 300)
    r_check "the $m study completes ($st)" [ "$st" = done ]
    r_client results "$id" --csv >"$R_DIR/$m.csv" 2>>"$R_DIR/client.log"
done
head -n 3 "$R_DIR/ranged.csv" | sed 's/^/# /'
# CSV: row,status,reason,in.x,y,z (a reason may hold commas: fields from
# the end for the numbers)
neg=$(tail -n +2 "$R_DIR/ranged.csv" | awk -F, '$(NF-1) < 0' | wc -l)
bad=$(tail -n +2 "$R_DIR/ranged.csv" | awk -F, '$2 == "invalid_output"' | wc -l)
okin=$(tail -n +2 "$R_DIR/ranged.csv" | awk -F, '$2 == "ok" && $(NF-1) >= 0 && $(NF-1) <= 1' | wc -l)
r_diag "ranged: $(tail -n +2 "$R_DIR/ranged.csv" | wc -l) rows, $neg with y < 0, $bad invalid_output, $okin ok"
all_bad() { [ "$bad" -eq "$neg" ] && [ "$neg" -gt 0 ]; }
r_check "every row with y < 0 is failed as invalid_output ($bad of $neg)" all_bad
r_check "every row inside the range is ok ($okin of $((200 - neg)))" [ "$okin" -eq $((200 - neg)) ]
r_check "the reason names the output, its value and the range" \
    grep -q "output y is -0\.[0-9]*, outside the range \[0, 1\] the model declares" "$R_DIR/ranged.csv"
r_check "the broker says so in its log" grep -q "outputs the model cannot produce" "$log"
pok=$(tail -n +2 "$R_DIR/plain.csv" | awk -F, '$2 == "ok"' | wc -l)
r_check "without the declared range the same answers are all ok ($pok of 200)" [ "$pok" -eq 200 ]
r_stop "$R_WORKER_PID"
r_stop "$R_BROKER_PID"
[ "$R_FAILED" -eq 0 ]
