#!/bin/sh
# model_routing.sh - the broker learns which worker can fly what (protocol
# version 2: ready announces each model with its digest). A model "twice"
# (y = x1 + 2 x2, a Python program over the lines protocol) is on the
# broker's model path. A worker without it gets none of its jobs (it flies
# a sumsq6 study meanwhile) and the study waits with the reason in its
# status; a worker with another version of the model (the same manifest
# with another help text: another digest) is refused for it and gets none
# of its jobs either; a worker with the broker's version joins and the
# study finishes, every row exactly x1 + 2 x2. A study of a built-in model
# with no worker at all says to start one. A study whose spec breaks
# the manifest's bounds is refused at submit, before any worker sees it.
. "$(dirname "$0")/worker_lib.inc"

unset TSIMOA_MODEL_PATH
mkdir -p "$T_DIR/m1" "$T_DIR/m2" "$T_DIR/none"
manifest() { # DIR HELP
    cat >"$1/twice.json" <<EOF
{ "name": "twice", "help": "$2",
  "inputs": [ { "name": "x1", "default": 1, "min": -10, "max": 10 },
              { "name": "x2", "default": 0.5, "min": -10, "max": 10 } ],
  "outputs": [ { "name": "y" } ],
  "run": { "protocol": "lines", "command": ["python3", "twice.py"] } }
EOF
    cat >"$1/twice.py" <<'EOF'
import sys
for line in sys.stdin:
    x1, x2 = (float(v) for v in line.split())
    print("%.17g" % (x1 + 2 * x2), flush=True)
EOF
}
manifest "$T_DIR/m1" "y = x1 + 2 x2"
manifest "$T_DIR/m2" "y = x1 + 2 x2 (another version)"

t_start_broker mr --model-path "$T_DIR/m1"
t_check "the broker is up with the model path" [ -n "$T_CLIENTS" ]

cat >"$T_DIR/tw.json" <<'SPEC'
{ "name": "it-route-twice", "kind": "mc", "model": "twice",
  "factors": [ { "name": "x1", "dist": "uniform", "tolerance": 3 },
               { "name": "x2", "dist": "normal", "sigma": 1 } ],
  "design": { "samples": 300, "seed": 4 } }
SPEC
cat >"$T_DIR/bad.json" <<'SPEC'
{ "name": "it-route-bad", "kind": "mc", "model": "twice",
  "factors": [ { "name": "x1", "dist": "uniform", "tolerance": 30 } ],
  "design": { "samples": 10 } }
SPEC
t_client submit "$T_DIR/bad.json" >/dev/null 2>"$T_DIR/err"
t_check "a factor beyond the manifest's bounds is refused at submit" \
    grep -q "factors\[0\]: x1 uniform on -29 .. 31 leaves the input.s bounds -10 .. 10 (model twice" "$T_DIR/err"

# no worker yet: a study of a built-in model waits for any worker host
t_spec_mc "$T_DIR/ls0.json" it-route-ls0 20 3
ls0=$(t_submit "$T_DIR/ls0.json")
t_client status "$ls0" >"$T_DIR/st0"
t_check "a built-in model's study with no worker says to start a worker host" \
    grep -q "waiting for a worker with model 'lifesat' (digest [0-9a-f]*): start a worker host (tsimoa-worker --broker" "$T_DIR/st0"

# worker A: the built-in models only
t_start_workers a 1 --model-path "$T_DIR/none"
A=$T_WORKER_PID
tw=$(t_submit "$T_DIR/tw.json")
t_need "$tw" "the twice study is accepted (the broker validates it against the manifest)"
t_spec_mc "$T_DIR/ls.json" it-route-ls 200 2
ls=$(t_submit "$T_DIR/ls.json")
t_wait "$ls"
t_check "worker A flies the lifesat study" [ "$(t_state "$ls")" = done ]
t_check "but none of the twice study's rows" [ "$(t_field "$tw" rows_done)" = 0 ]
t_client status "$tw" >"$T_DIR/st"
digest=$(sed -n "s/.*waiting for a worker with model 'twice' (digest \([0-9a-f]*\)).*/\1/p" "$T_DIR/st")
t_check "its status says why it waits, with the model's digest (${digest:-none})" [ ${#digest} -eq 64 ]
t_check "... and what would end the wait" \
    grep -q "(digest $digest): start a worker host whose --model-path holds twice.json" "$T_DIR/st"

# worker C: another version of the model
t_start_workers c 1 -v --model-path "$T_DIR/m2"
C=$T_WORKER_PID
i=0
while ! grep -q "refused for model 'twice'" "$T_DIR/mr-broker.log" && [ $i -lt 200 ]; do
    sleep 0.1; i=$((i + 1))
done
t_check "the broker refuses worker C for the model (logged)" \
    grep -q "refused for model 'twice': its digest" "$T_DIR/mr-broker.log"
t_client status "$tw" >"$T_DIR/st"
t_check "the status names the other version" \
    grep -q "1 connected worker has another version of it (digest [0-9a-f]*): give the worker hosts the broker's files of the model and restart them" "$T_DIR/st"
t_check "worker C got none of its rows" [ "$(t_field "$tw" rows_done)" = 0 ]

# worker B: the broker's version
t_start_workers b 2 -v --model-path "$T_DIR/m1"
B=$T_WORKER_PID
t_wait "$tw"
t_check "with worker B the study finishes" [ "$(t_state "$tw")" = done ]
t_check "no row failed" [ "$(t_field "$tw" rows_failed)" = 0 ]
t_client results "$tw" --csv >"$T_DIR/tw.csv"
bad=$(awk -F, 'NR > 1 { x1 = $4; x2 = $5; y = $6; if (y != x1 + 2 * x2) n++ } END { print n + 0 }' "$T_DIR/tw.csv")
lines=$(wc -l <"$T_DIR/tw.csv")
t_check "every row is x1 + 2 x2 ($bad differ), 300 rows ($lines lines)" sh -c "[ '$bad' = 0 ] && [ $lines -eq 301 ]"
t_check "worker B logged its jobs of the study" grep -q "job [0-9]* study $tw:" "$T_DIR/b-worker.log"
t_check "worker C flew none of them (it logged no job of it)" sh -c "! grep -q \"job [0-9]* study $tw:\" \"$T_DIR/c-worker.log\""

# a broker restarted with another version of the model does not resume a
# study of the old one: its rows would mix two versions
for p in $A $B $C; do t_stop "$p"; done
t_client status "$tw" >/dev/null
rs=$(t_submit "$T_DIR/tw.json")
t_need "$rs" "a second twice study is accepted"
t_check "with no worker it stays queued" [ "$(t_state "$rs")" = queued ]
t_stop "$T_BROKER_PID"
manifest "$T_DIR/m1" "y = x1 + 2 x2, edited while the broker was down"
t_start_broker mr --model-path "$T_DIR/m1"
t_check "the broker restarts on the same store" [ -n "$T_CLIENTS" ]
t_client status "$rs" >"$T_DIR/st"
t_check "the study of the old version fails its resume, saying why" \
    grep -q "failed.*cannot resume: model 'twice' changed since the study was submitted" "$T_DIR/st"
t_check "the finished study keeps its rows" [ "$(t_field "$tw" rows_done)" = 300 ]
t_done
