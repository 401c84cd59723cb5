#!/bin/sh
# models_examples.sh - the shipped example models of conf/models through a
# real broker and two worker hosts that find them on --model-path: the C
# plug-in borehole (a Monte Carlo study) and the Python lines program
# ishigami (a Sobol study). Every row is what the model computes in this
# process, to the last bit (the plug-in called through ctypes, the Python
# function imported); the Ishigami Sobol indices hold the exact values in
# their bootstrap intervals. Also `tsimoa models` and `models show`.
. "$(dirname "$0")/worker_lib.inc"

ROOT=$(cd "$(dirname "$0")/../.." && pwd)
MODELS="$ROOT/conf/models"
PY=python3

t_check "the borehole plug-in is built (make)" [ -f "$MODELS/borehole.so" ]

# --- tsimoa models ------------------------------------------------------------
"$TSIMOA_BIN/tsimoa" --model-path "$MODELS" models >"$T_DIR/models.txt" 2>"$T_DIR/models.err"
t_check "models exits 0 on the shipped directory" [ $? -eq 0 ]
t_check "models lists borehole as a plugin from its manifest" \
    grep -q "^borehole (plugin) $MODELS/borehole.json" "$T_DIR/models.txt"
t_check "models lists ishigami over lines with its inputs" \
    sh -c "grep -q '^ishigami (lines)' '$T_DIR/models.txt' && grep -q 'inputs   x1, x2, x3' '$T_DIR/models.txt'"
t_check "models lists the built-ins" grep -q "^lifesat (built-in) built-in" "$T_DIR/models.txt"
"$TSIMOA_BIN/tsimoa" models --model-path "$MODELS" --json >"$T_DIR/models.json"
t_check "models --json: every model with protocol, origin and a 64-digit digest" $PY - "$T_DIR/models.json" <<'PYEOF'
import json, sys
j = json.load(open(sys.argv[1]))
m = {e["name"]: e for e in j["models"]}
assert m["borehole"]["protocol"] == "plugin" and m["ishigami"]["protocol"] == "lines"
assert m["lifesat"]["origin"] == "built-in"
assert all(len(e["digest"]) == 64 for e in j["models"]) and not j["problems"]
assert [i["name"] for i in m["borehole"]["inputs"]] == ["rw", "r", "Tu", "Hu", "Tl", "Hl", "L", "Kw"]
PYEOF
# show --json prints a manifest: loaded again, it is the same model
mkdir -p "$T_DIR/again"
"$TSIMOA_BIN/tsimoa" --model-path "$MODELS" models show ishigami --json >"$T_DIR/again/ishigami.json"
cp "$MODELS/ishigami.py" "$T_DIR/again/"
"$TSIMOA_BIN/tsimoa" --model-path "$T_DIR/again" models >"$T_DIR/again.txt" 2>&1
rc=$?
t_check "models show --json writes a manifest that loads as the same model" \
    sh -c "[ $rc -eq 0 ] && grep -q '^ishigami (lines) $T_DIR/again/ishigami.json' '$T_DIR/again.txt'"
# ... with every number as it was (cJSON's printer would give 0.3 and 1)
mkdir -p "$T_DIR/exact" "$T_DIR/exact2"
cp "$MODELS/ishigami.py" "$T_DIR/exact/"
cp "$MODELS/ishigami.py" "$T_DIR/exact2/"
cat >"$T_DIR/exact/exact.json" <<'JSONEOF'
{ "name": "exact", "inputs": [ { "name": "x1", "default": 0.30000000000000004, "min": -1.0000000000000002, "max": 1 },
  { "name": "x2", "default": 0 }, { "name": "x3", "default": 0 } ],
  "outputs": [ { "name": "y", "range": [-0.1, 100.00000000000001] } ],
  "run": { "protocol": "lines", "command": ["python3", "ishigami.py"] } }
JSONEOF
"$TSIMOA_BIN/tsimoa" --model-path "$T_DIR/exact" models show exact --json >"$T_DIR/exact2/exact.json"
t_check "models show --json keeps every number of the manifest exactly" $PY - "$T_DIR/exact2/exact.json" <<'PYEOF'
import json, sys
j = json.load(open(sys.argv[1]))
x1 = j["inputs"][0]
assert (x1["default"], x1["min"], x1["max"]) == (0.30000000000000004, -1.0000000000000002, 1), x1
assert j["outputs"][0]["range"] == [-0.1, 100.00000000000001], j["outputs"][0]
PYEOF
"$TSIMOA_BIN/tsimoa" models show lifesat >"$T_DIR/lifesat.txt"
t_check "models show documents a built-in model (inputs, units, defaults)" \
    grep -q "^  mass  *kg  *1560" "$T_DIR/lifesat.txt"
"$TSIMOA_BIN/tsimoa" models show nosuch >/dev/null 2>"$T_DIR/nosuch.err"
rc=$?
t_check "models show of an unknown model exits 2 and lists the models" \
    sh -c "[ $rc -eq 2 ] && grep -q 'no model .nosuch. here (models: lifesat' '$T_DIR/nosuch.err'"
"$TSIMOA_BIN/tsimoa" --model-path "$T_DIR/modles:$MODELS" models >"$T_DIR/typo.txt" 2>&1
rc=$?
t_check "models names a directory of the path that does not exist (a typo), exit 0" \
    sh -c "[ $rc -eq 0 ] && grep -q '^  $T_DIR/modles does not exist (skipped)' '$T_DIR/typo.txt' && grep -q '^ishigami ' '$T_DIR/typo.txt'"
TSIMOA_MODEL_PATH="$MODELS" "$TSIMOA_BIN/tsimoa" fly --model ishigami --set x1=1 --set x2=2 --set x3=3 --json \
    >"$T_DIR/fly.json"
t_check "fly flies a lines model found through \$TSIMOA_MODEL_PATH" \
    $PY -c "import json,sys,math; sys.path.insert(0,'$MODELS'); import ishigami; \
y=json.load(open('$T_DIR/fly.json'))['y']; assert abs(y - ishigami.ishigami(1.0,2.0,3.0)) < 1e-12, y"

# --- docs/MODELS.md's own examples, copied from the page ----------------------
# doc_block FILE LINE1 [LINE2]: the indented code block of FILE whose first
# line is LINE1 (and second LINE2), without its indentation
doc_block() {
    awk -v a="    $2" -v b="${3+    $3}" '
        on && $0 != "" && substr($0, 1, 4) != "    " { exit }
        on { print substr($0, 5); next }
        b == "" && $0 == a { on = 1; print substr($0, 5); next }
        b != "" && prev == a && $0 == b { on = 1; print substr(prev, 5); print substr($0, 5) }
        { prev = $0 }' "$1"
}
DOC="$ROOT/docs/MODELS.md"
D="$T_DIR/doc"
mkdir -p "$D/lines" "$D/mine" "$D/dakota"
doc_block "$DOC" '{' '  "name": "ishigami",' >"$D/lines/ishigami.json"
doc_block "$DOC" 'import math, os, sys' >"$D/lines/ishigami.py"
"$TSIMOA_BIN/tsimoa" --model-path "$D/lines" fly --model ishigami --set x1=1 --set x2=2 --set x3=3 \
    >"$D/lines.out" 2>&1
t_check "MODELS.md: the manifest and the Python program fly as the page shows ($(tr -s ' \n' ' ' <"$D/lines.out"))" \
    sh -c "tr -s ' \n' ' ' <'$D/lines.out' | grep -qx 'ishigami: ok y 13.445139 '"
doc_block "$DOC" '#include <tsimoa/model.h>' >"$D/mine/mine.c"
doc_block "$DOC" '{' '  "name": "mine",' >"$D/mine/mine.json"
cc -O2 -fPIC -shared -I"$ROOT/include" "$D/mine/mine.c" -o "$D/mine/libmine.so" -lm 2>"$D/cc.err"
t_check "MODELS.md: the plug-in builds with the page's command and the source tree's include/ ($(cat "$D/cc.err"))" [ -f "$D/mine/libmine.so" ]
"$TSIMOA_BIN/tsimoa" --model-path "$D/mine" fly --model mine --set x=3 >"$D/mine.out" 2>&1
t_check "MODELS.md: the plug-in and its manifest fly as the page says ($(tr -s ' \n' ' ' <"$D/mine.out"))" \
    sh -c "tr -s ' \n' ' ' <'$D/mine.out' | grep -qx 'mine: ok y 18.000000 m '"
# a manifest that does not agree with the table: what differs, in words
mkdir -p "$D/mism"
cp "$D/mine/libmine.so" "$D/mism/"
sed 's/"default": 2.0 }/"default": 3.0 }/' "$D/mine/mine.json" >"$D/mism/mine.json"
"$TSIMOA_BIN/tsimoa" --model-path "$D/mism" models >/dev/null 2>"$D/mism.err"
t_check "a plug-in whose default differs from its manifest's: said so, 'no bounds' for none ($(cat "$D/mism.err"))" \
    grep -q "libmine.so: input k has default 2, no bounds; the manifest 3, no bounds: make the manifest and the library's table agree" "$D/mism.err"
doc_block "$DOC" '{' '  "name": "text_book",' >"$D/dakota/text_book.json"
doc_block "$DOC" '#!/bin/sh' >"$D/dakota/text_book.sh"
chmod +x "$D/dakota/text_book.sh"
"$TSIMOA_BIN/tsimoa" --model-path "$D/dakota" fly --model text_book --set x1=0.5 --set x2=-1.25 \
    >"$D/dakota.out" 2>&1
t_check "MODELS.md: the Dakota manifest and driver give the page's results file ($(tr -s ' \n' ' ' <"$D/dakota.out"))" \
    sh -c "tr -s ' \n' ' ' <'$D/dakota.out' | grep -qx 'text_book: ok f 25.691406 c1 0.875000 c2 1.312500 '"

# --- through the broker and two workers -------------------------------------
t_start_broker ex --model-path "$MODELS" || { t_fail "the broker starts"; t_done; exit 1; }
t_ok "the broker starts with the model path"
t_start_workers w1 1 --model-path "$MODELS"
W1=$T_WORKER_PID
t_start_workers w2 1 --set model_path="$MODELS"
W2=$T_WORKER_PID

id=$(t_submit "$ROOT/conf/studies/borehole_mc.json")
t_need "$id" "the borehole study is accepted"
t_wait "$id"
t_check "borehole study done" [ "$(t_state "$id")" = done ]
t_client results "$id" --csv >"$T_DIR/borehole.csv"
t_check "borehole: 2000 rows, each what the plug-in computes in this process" \
    $PY - "$T_DIR/borehole.csv" "$MODELS/borehole.so" <<'PYEOF'
import ctypes as C, csv, sys
class Model(C.Structure):
    _fields_ = [("abi", C.c_uint), ("name", C.c_char_p), ("help", C.c_char_p),
                ("ninputs", C.c_size_t), ("inputs", C.c_void_p),
                ("noutputs", C.c_size_t), ("outputs", C.c_void_p),
                ("nstatuses", C.c_size_t), ("statuses", C.c_void_p),
                ("check", C.c_void_p), ("run", C.c_void_p), ("run_batch", C.c_void_p)]
lib = C.CDLL(sys.argv[2])
t = Model.in_dll(lib, "tsimoa_model_table")
run = C.CFUNCTYPE(C.c_int, C.POINTER(C.c_double), C.POINTER(C.c_double))(t.run)
rows = list(csv.DictReader(open(sys.argv[1])))
names = ["rw", "r", "Tu", "Hu", "Tl", "Hl", "L", "Kw"]
assert len(rows) == 2000 and len({r["row"] for r in rows}) == 2000, len(rows)
for r in rows:
    x = (C.c_double * 8)(*[float(r["in." + n]) for n in names])
    y = (C.c_double * 1)()
    assert run(x, y) == 0 and r["status"] == "ok"
    assert y[0] == float(r["flow"]), (r, y[0])
PYEOF

id=$(t_submit "$ROOT/conf/studies/ishigami_sobol.json")
t_need "$id" "the Ishigami Sobol study is accepted"
t_wait "$id"
t_check "ishigami study done" [ "$(t_state "$id")" = done ]
t_client results "$id" --csv >"$T_DIR/ishigami.csv"
t_check "ishigami: 20000 rows, each what the Python function computes" \
    $PY - "$T_DIR/ishigami.csv" "$MODELS" <<'PYEOF'
import csv, sys
sys.path.insert(0, sys.argv[2])
import ishigami
rows = list(csv.DictReader(open(sys.argv[1])))
assert len(rows) == 20000 and len({r["row"] for r in rows}) == 20000, len(rows)
for r in rows:
    y = ishigami.ishigami(float(r["in.x1"]), float(r["in.x2"]), float(r["in.x3"]))
    assert r["status"] == "ok" and y == float(r["y"]), (r, y)
PYEOF
t_client results "$id" --json >"$T_DIR/ishigami.json"
t_check "ishigami: the exact Sobol indices lie in their bootstrap intervals" \
    $PY - "$T_DIR/ishigami.json" "$MODELS" <<'PYEOF'
import json, sys
sys.path.insert(0, sys.argv[2])
import ishigami
s1, st = ishigami.ishigami_exact()
sec = [s for s in json.load(open(sys.argv[1]))["tables"]["sections"] if s.get("kind") == "sobol"][0]
for i, f in enumerate(sec["factors"]):
    print("# %s S1 %.4f [%.4f, %.4f] exact %.4f; ST %.4f [%.4f, %.4f] exact %.4f" % (
        f["name"], f["s1"], f["s1_lo"], f["s1_hi"], s1[i], f["st"], f["st_lo"], f["st_hi"], st[i]))
    assert f["s1_lo"] <= s1[i] <= f["s1_hi"] and f["st_lo"] <= st[i] <= f["st_hi"], f
PYEOF
t_check "both worker hosts flew rows" \
    sh -c "grep -q 'models: .*borehole ishigami' '$T_DIR/w1-worker.log' && grep -q 'models: .*borehole ishigami' '$T_DIR/w2-worker.log'"
t_stop "$W1"
t_check "worker host 1 stops with status 0 (its Python program with it)" [ $? -eq 0 ]
t_stop "$W2"
t_check "worker host 2 stops with status 0" [ $? -eq 0 ]
t_done
