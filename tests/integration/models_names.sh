#!/bin/sh
# models_names.sh - a model whose names are the edges of what a manifest
# allows (inputs row, status, reason and x beside an output x, SQL words,
# names that look like numbers, 63 characters, an output in_x) and whose
# outcomes and failure reasons hold commas, quotes, tabs and UTF-8, through
# a real broker and a worker: results --csv reads back per RFC 4180,
# --json --rows as JSON, export --sqlite with the CSV's columns and values,
# each with every name and reason exactly; rows of the model's other
# outcomes (statuses after the first) are drawn by plot, as they count in
# the report's statistics; and manifests naming an outcome as tsimoa's own
# failure statuses, or "ok" after the first, are left out with the fix.
. "$(dirname "$0")/worker_lib.inc"

PY=python3
M="$T_DIR/models"
mkdir -p "$M"
L=LLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLLL   # 63 characters
cat >"$M/hostile.json" <<EOF2
{ "name": "hostile", "help": "names at the edges of the rules",
  "inputs": [ { "name": "row", "default": 1 }, { "name": "status", "default": 2 },
              { "name": "reason", "default": 3 }, { "name": "x", "default": 4 },
              { "name": "select", "default": 0.5 }, { "name": "123", "default": 6 },
              { "name": "1e5", "default": 7 }, { "name": "$L", "default": 8 } ],
  "outputs": [ { "name": "x" }, { "name": "order" }, { "name": "group" }, { "name": "0" },
               { "name": "1e5" }, { "name": "NULL" }, { "name": "$L" }, { "name": "in_x" } ],
  "statuses": [ "good", "other", "Failed" ],
  "run": { "protocol": "lines", "command": ["sh", "hostile.sh"], "timeout_ms": 30000 } }
EOF2
# the answer: the eight inputs as the eight outputs; by the input row's
# integer part, a failure with UTF-8, a comma and quotes, one with a tab,
# or the outcome "other" or "Failed" (not tsimoa's "failed")
cat >"$M/hostile.sh" <<'EOF2'
while read a b c d e f g h; do
    case $a in *e*) k=0 ;; *) k=${a%%.*} ;; esac
    case $k in
    1) printf 'error caf\303\251, "q" \342\234\223 \360\237\232\200\n' ;;
    2) echo "$a $b $c $d $e $f $g $h other" ;;
    3) echo "$a $b $c $d $e $f $g $h Failed" ;;
    4) printf 'error tab\there\n' ;;
    *) echo "$a $b $c $d $e $f $g $h" ;;
    esac
done
EOF2
"$TSIMOA_BIN/tsimoa" --model-path "$M" models >"$T_DIR/models.txt" 2>&1
t_check "the model with the edge names loads" grep -q "^hostile (lines)" "$T_DIR/models.txt"

t_start_broker n --model-path "$M" || { t_fail "the broker starts"; t_done; exit 1; }
t_start_workers w 1 --model-path "$M"
cat >"$T_DIR/st.json" <<'EOF2'
{ "name": "names-mc", "kind": "mc", "model": "hostile",
  "factors": [ { "name": "row", "dist": "uniform", "lo": 0, "hi": 8 },
               { "name": "select", "dist": "uniform", "lo": 0, "hi": 1 } ],
  "design": { "samples": 80, "seed": 5 }, "responses": [ "x", "0", "NULL" ] }
EOF2
id=$(t_submit "$T_DIR/st.json")
t_need "$id" "the study is accepted"
t_wait "$id"
t_check "the study is done" [ "$(t_state "$id")" = done ]
t_client results "$id" --csv >"$T_DIR/r.csv"
t_client results "$id" --json --rows >"$T_DIR/r.json"
t_client export "$id" --sqlite "$T_DIR/r.sqlite"
t_client plot "$id" --histogram 0 -o "$T_DIR/h.svg" >/dev/null
t_check "every format carries every name, outcome and reason exactly" \
    $PY - "$T_DIR" "$id" "$L" <<'PYEOF'
import csv, json, math, sqlite3, sys
d, sid, L = sys.argv[1], sys.argv[2], sys.argv[3]
ins = ["row", "status", "reason", "x", "select", "123", "1e5", L]
outs = ["x", "order", "group", "0", "1e5", "NULL", L, "in_x"]
head = ["row", "status", "reason"] + ["in." + n for n in ins] + outs
rows = list(csv.reader(open(d + "/r.csv", encoding="utf-8", newline="")))
assert rows[0] == head, rows[0]
rows = rows[1:]
assert len(rows) == 80 and [int(r[0]) for r in rows] == list(range(80)), len(rows)
count = {}
for r in rows:
    k = int(math.floor(float(r[3])))
    want = {1: ("failed", 'caf\u00e9, "q" \u2713 \U0001f680'), 2: ("other", None),
            3: ("Failed", None), 4: ("failed", "tab?here")}.get(k, ("ok", ""))
    assert r[1] == want[0], r
    if want[1] is not None:
        assert r[2] == want[1], r
    if r[1] != "failed":
        assert [float(v) for v in r[11:]] == [float(v) for v in r[3:11]], r
    count[r[1]] = count.get(r[1], 0) + 1
assert set(count) == {"ok", "failed", "other", "Failed"}, count
js = json.load(open(d + "/r.json", encoding="utf-8"))["rows"]
assert len(js) == 80
for r, j in zip(rows, js):
    assert j["row"] == int(r[0]) and j["status"] == r[1] and j.get("reason", "") == r[2], (r, j)
    assert list(j["inputs"]) == ins and list(j["outputs"]) == outs, j
    assert [float(v) for v in r[3:11]] == list(j["inputs"].values()), j
db = sqlite3.connect(d + "/r.sqlite")
cur = db.execute("SELECT * FROM study_%s ORDER BY row" % sid)
assert [c[0] for c in cur.description] == head, cur.description
for r, s in zip(rows, cur.fetchall()):
    assert list(s[:2]) == [int(r[0]), r[1]] and (s[2] or "") == r[2], (r, s)
    assert [("" if v is None else float(v)) for v in s[3:]] == \
        [("" if v == "" else float(v)) for v in r[3:]], (r, s)
# the plot draws every row with a result: the normal outcome and the others
n = count["ok"] + count["other"] + count["Failed"]
svg = open(d + "/h.svg", encoding="utf-8").read()
assert ("n = %d," % n) in svg, (n, [l for l in svg.splitlines() if "n = " in l][:3])
print("# rows: %s" % count)
PYEOF

# outcomes named as tsimoa's own failure statuses, or ok after the first
for st in '"good", "lost"' '"ok", "invalid_output"' '"landed", "ok"'; do
    n=$((${n:-0} + 1))
    sed -e "s/\"name\": \"hostile\"/\"name\": \"bad$n\"/" -e "s/\"statuses\": \[.*\]/\"statuses\": [ $st ]/" \
        "$M/hostile.json" >"$T_DIR/bad$n.json"
done
mkdir -p "$T_DIR/bad" && mv "$T_DIR"/bad?.json "$T_DIR/bad/" && cp "$M/hostile.sh" "$T_DIR/bad/"
"$TSIMOA_BIN/tsimoa" --model-path "$T_DIR/bad" models >/dev/null 2>"$T_DIR/bad.err"
t_check "an outcome named lost is left out with the fix" \
    grep -q "bad1.json: statuses\[1\]: 'lost' is reserved for rows that fail .*: use another name" "$T_DIR/bad.err"
t_check "an outcome named invalid_output is left out with the fix" \
    grep -q "bad2.json: statuses\[1\]: 'invalid_output' is reserved" "$T_DIR/bad.err"
t_check "an outcome ok after the first is left out with the fix" \
    grep -q "bad3.json: statuses\[1\]: 'ok' is what results and exports write for the normal outcome (statuses\[0\], 'landed'): .*put \"ok\" first" "$T_DIR/bad.err"
t_done
