#!/bin/sh
# dakota.sh - protocol "dakota" end to end, through a real broker and two
# workers: the shipped text_book driver (conf/models/text_book.json, study
# conf/studies/text_book_mc.json) gives row for row what the function
# computes - recomputed here from each row's inputs, to the last bit; a
# driver that writes no results file, reports FAIL, writes garbage or the
# wrong count, exits non-zero or hangs past timeout_ms fails only its own
# row, with the reason and its kept work directory; every other row is
# right, and the same workers then serve the next study.
. "$(dirname "$0")/worker_lib.inc"

if ! command -v python3 >/dev/null 2>&1; then
    t_ok "# SKIP python3 is needed to recompute the rows"
    t_done
    exit 0
fi

# a second model directory: a driver that misbehaves on purpose, told how
# by its inputs (an L9 over mode x kind gives the nine behaviours once each)
mkdir -p "$T_DIR/models" "$T_DIR/work"
cat >"$T_DIR/models/flaky.sh" <<'EOF'
#!/bin/sh
m=$(awk '$2 == "mode" { a = $1 } $2 == "kind" { b = $1 } END { print 3 * a + b }' "$1")
x=$(awk '$2 == "x" { print $1 }' "$1")
case $m in
1) echo FAIL >"$2" ;;
2) echo "no results written" ;;
3) echo "Segmentation fault" >"$2" ;;
4) exec sleep 3600 ;;
5) echo "bad input deck" >&2; exit 3 ;;
7) printf '1\n2\n3\n' >"$2" ;;
*) awk -v m="$m" -v x="$x" 'BEGIN { printf "%.17g y\n", m * x + 1 }' >"$2" ;;
esac
EOF
chmod +x "$T_DIR/models/flaky.sh"
cat >"$T_DIR/models/flaky.json" <<EOF
{ "name": "flaky", "help": "a driver that fails on purpose",
  "inputs": [ { "name": "mode", "default": 0 }, { "name": "kind", "default": 0 },
              { "name": "x", "default": 0.3 } ],
  "outputs": [ { "name": "y" } ],
  "run": { "protocol": "dakota", "command": ["./flaky.sh"], "workdir": "$T_DIR/work",
           "concurrency": 2, "timeout_ms": 4000 } }
EOF
cat >"$T_DIR/flaky-study.json" <<'EOF'
{ "name": "it-flaky", "kind": "oa", "model": "flaky",
  "factors": [ { "name": "mode", "levels": [0, 1, 2] }, { "name": "kind", "levels": [0, 1, 2] } ],
  "design": { "array": "L9" } }
EOF

# a driver that leaves a process running in the background (`cmd &`):
# it must end with its row, not outlive it
cat >"$T_DIR/models/bg.sh" <<'EOF'
#!/bin/sh
sleep 300 &
echo $! >>"$TSIMOA_MODEL_DIR/bg.pids"
echo "1 y" >"$2"
EOF
chmod +x "$T_DIR/models/bg.sh"
cat >"$T_DIR/models/bg.json" <<EOF
{ "name": "bg", "help": "a driver that leaves a background process",
  "inputs": [ { "name": "x", "default": 0 } ], "outputs": [ { "name": "y" } ],
  "run": { "protocol": "dakota", "command": ["./bg.sh"], "workdir": "$T_DIR/work",
           "concurrency": 2 } }
EOF
cat >"$T_DIR/bg-study.json" <<'EOF'
{ "name": "it-bg", "kind": "oa", "model": "bg",
  "factors": [ { "name": "x", "levels": [0, 1, 2] } ], "design": { "array": "L9" } }
EOF

MP="$PWD/conf/models:$T_DIR/models"
t_start_broker dk --model-path "$MP" || { t_fail "the broker starts with --model-path"; t_done; exit 1; }
t_ok "the broker starts with --model-path conf/models and a test directory"
t_start_workers dk 2 --model-path "$MP"
t_wait_children "$T_WORKER_PID" 2
kids=$(t_children "$T_WORKER_PID" | tr '\n' ' ')

# 1. the shipped example, row for row
id=$(t_submit conf/studies/text_book_mc.json)
t_need "$id" "the text_book study is accepted (see the broker log)"
t_ok "the text_book study is accepted ($id)"
t_wait "$id"
t_check "the text_book study is done" [ "$(t_state "$id")" = done ]
t_client results "$id" --csv >"$T_DIR/tb.csv"
python3 - "$T_DIR/tb.csv" >"$T_DIR/tb.check" <<'EOF'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
bad = [r["row"] for r in rows if r["status"] != "ok"]
wrong = []
for r in rows:
    x1, x2 = float(r["in.x1"]), float(r["in.x2"])
    a, b = x1 - 1, x2 - 1
    want = {"f": a * a * a * a + b * b * b * b, "c1": x1 * x1 - x2 / 2, "c2": x2 * x2 - x1 / 2}
    if any(r[k] == "" or float(r[k]) != v for k, v in want.items()):
        wrong.append(r["row"])
print(len(rows), len(set(r["row"] for r in rows)), len(bad), len(wrong))
EOF
read -r n nuniq nbad nwrong <"$T_DIR/tb.check"
t_check "400 rows, each row number once ($n, $nuniq)" [ "$n.$nuniq" = 400.400 ]
t_check "every row ok ($nbad not)" [ "$nbad" = 0 ]
t_check "every row is what text_book computes from its inputs, to the last bit ($nwrong differ)" \
    [ "$nwrong" = 0 ]

# 2. the misbehaving driver: each failure its own row's
id2=$(t_submit "$T_DIR/flaky-study.json")
t_need "$id2" "the flaky study is accepted (see the broker log)"
t_wait "$id2"
t_check "the flaky study ends done (failed rows are results too)" [ "$(t_state "$id2")" = done ]
t_client results "$id2" --csv >"$T_DIR/fl.csv"
python3 - "$T_DIR/fl.csv" >"$T_DIR/fl.check" <<'EOF'
import csv, os, sys
want = {1: "the driver reported a failed evaluation",
        2: "the driver wrote no results file; it said: no results written",
        3: "'Segmentation' is not a number",
        4: "ran past timeout_ms (4000 ms): killed",
        5: "exited with status 3; it said: bad input deck",
        7: "unexpected '2' after the 1 value expected"}
rows = list(csv.DictReader(open(sys.argv[1])))
seen, out = set(), []
for r in rows:
    m = int(float(r["in.mode"])) * 3 + int(float(r["in.kind"]))
    seen.add(m)
    if m in want:
        why = r["reason"]
        kept = why.split("(work directory kept: ")[-1].rstrip(")")
        ok = (r["status"] != "ok" and want[m] in why and r["y"] == ""
              and os.path.isfile(os.path.join(kept, "params.in")))
        out.append("%d %s %s" % (m, "ok" if ok else "BAD", why.replace(" ", "_")))
    else:
        x = float(r["in.x"])
        ok = r["status"] == "ok" and r["y"] != "" and float(r["y"]) == m * x + 1
        out.append("%d %s -" % (m, "ok" if ok else "BAD"))
print(len(rows), len(seen))
print("\n".join(sorted(out)))
EOF
read -r n nseen <"$T_DIR/fl.check"
t_check "nine rows, the nine behaviours once each ($n, $nseen)" [ "$n.$nseen" = 9.9 ]
while read -r m verdict why; do
    case $m in
    0|6|8) t_check "row with behaviour $m: ok and what the driver computes" [ "$verdict" = ok ] ;;
    *) t_check "row with behaviour $m fails alone with its reason and kept directory ($why)" \
           [ "$verdict" = ok ] ;;
    esac
done <<EOF
$(tail -n +2 "$T_DIR/fl.check")
EOF
t_check "only the six failed rows left work directories ($(ls "$T_DIR/work" | wc -l))" \
    [ "$(ls "$T_DIR/work" | wc -l)" -eq 6 ]

# 3. the workers go on: same children, the next study done
t_check "the worker host and its children are the ones that started" \
    [ "$(t_children "$T_WORKER_PID" | tr '\n' ' ')" = "$kids" ]
id3=$(t_submit conf/studies/text_book_mc.json)
t_need "$id3" "a third study is accepted"
t_wait "$id3"
t_check "the same workers then fly the next study to done" [ "$(t_state "$id3")" = done ]
t_rows_sorted "$id" "$T_DIR/r1"
t_rows_sorted "$id3" "$T_DIR/r3"
t_check "and give the same rows to the last digit" t_same "$T_DIR/r1" "$T_DIR/r3"

# 4. what a driver leaves running in its process group ends with its row
id4=$(t_submit "$T_DIR/bg-study.json")
t_need "$id4" "the background-process study is accepted"
t_wait "$id4"
t_check "the study of a driver that leaves a background process is done" \
    [ "$(t_state "$id4")" = done ]
# gone, or a zombie waiting for init to reap it (killed either way)
s_alive() {
    for p in $(cat "$T_DIR/models/bg.pids" 2>/dev/null); do
        [ -e "/proc/$p" ] && ! grep -q '^[0-9]* (.*) Z' "/proc/$p/stat" 2>/dev/null && echo "$p"
    done
}
i=0
while [ -n "$(s_alive)" ] && [ $i -lt 100 ]; do sleep 0.05; i=$((i + 1)); done
left=$(s_alive | wc -l)
t_check "nine drivers left a background process each ($(wc -l <"$T_DIR/models/bg.pids"))" \
    [ "$(wc -l <"$T_DIR/models/bg.pids")" -eq 9 ]
t_check "none of them outlives its row ($left still running)" [ "$left" -eq 0 ]
for p in $(s_alive); do kill "$p" 2>/dev/null; done

t_stop "$T_WORKER_PID"
t_check "the worker host stops with status 0" [ $? -eq 0 ]
t_done
