#!/bin/sh
# models_crash_alone.sh - a plug-in that kills its worker on some rows:
# those rows alone are recorded as lost, every other row is flown
# (max_attempts 1: one charged loss is final). A worker child holds two
# jobs at once and flies them in turn; when it dies holding both, either
# row may have killed it, or the first row's result died unsent with the
# child. Charging them, the broker recorded healthy rows as "lost" next to
# rows that crash (10 of the 50 here). A row is charged only when it flew
# as its worker's only job.
. "$(dirname "$0")/worker_lib.inc"

if ! command -v cc >/dev/null 2>&1 || ! command -v python3 >/dev/null 2>&1; then
    t_ok "# SKIP cc and python3 are needed"
    t_done
    exit 0
fi
mkdir -p "$T_DIR/models"
cat >"$T_DIR/models/killer.c" <<'EOF'
#include <tsimoa/model.h>
#include <signal.h>
#include <time.h>
#include <unistd.h>
static const tsimoa_input s_in[] = { { "x", "", "", 0.5, 0, 1 }, { "ms", "", "", 0, 0, 100 } };
static const tsimoa_output s_out[] = { { "y", "", "" } };
static int s_run(const double *in, double *out)
{
    if ((int)(in[0] * 1000) % 8 == 0)
        kill(getpid(), SIGKILL); /* this row kills the worker child, every time */
    struct timespec ts = { 0, (long)(in[1] * 1e6) }; /* a slow row: ms milliseconds */
    nanosleep(&ts, NULL);
    out[0] = 2 * in[0];
    return 0;
}
const tsimoa_model tsimoa_model_table = { .abi = TSIMOA_MODEL_ABI, .name = "killer",
    .ninputs = 2, .inputs = s_in, .noutputs = 1, .outputs = s_out, .run = s_run };
EOF
cc -O2 -fPIC -shared -Iinclude "$T_DIR/models/killer.c" -o "$T_DIR/models/killer.so" ||
    { t_fail "the plug-in builds"; t_done; exit 1; }
cat >"$T_DIR/models/killer.json" <<'EOF'
{ "name": "killer", "inputs": [ { "name": "x", "default": 0.5, "min": 0, "max": 1 },
                                { "name": "ms", "default": 0, "min": 0, "max": 100 } ],
  "outputs": [ { "name": "y" } ], "run": { "protocol": "plugin", "library": "killer.so" } }
EOF
cat >"$T_DIR/study.json" <<'EOF'
{ "name": "it-killer", "kind": "mc", "model": "killer",
  "factors": [ { "name": "x", "dist": "uniform", "tolerance": 0.5 } ],
  "design": { "samples": 60, "seed": 3 } }
EOF
# a slow study of rows that never kill (x in 0.2996..0.3004: 299 and 300
# are not multiples of 8), 100 000 rows of 2 ms: 200 s, far longer than the
# killer study; submitted first, it keeps the worker busy throughout
cat >"$T_DIR/slow.json" <<'EOF'
{ "name": "it-slow", "kind": "mc", "model": "killer", "nominal": { "x": 0.3, "ms": 2 },
  "factors": [ { "name": "x", "dist": "uniform", "tolerance": 0.0004 } ],
  "design": { "samples": 100000, "seed": 5 } }
EOF
t_start_broker kb --model-path "$T_DIR/models" --set max_attempts=1 ||
    { t_fail "the broker starts"; t_done; exit 1; }
t_ok "the broker starts"
t_start_workers kb 1 --model-path "$T_DIR/models"
slow=$(t_submit "$T_DIR/slow.json")
t_need "$slow" "the slow study is accepted"
id=$(t_submit "$T_DIR/study.json")
t_need "$id" "the study is accepted"
t_wait "$id"
t_check "the study ends done" [ "$(t_state "$id")" = done ]
t_client results "$id" --csv >"$T_DIR/k.csv"
python3 - "$T_DIR/k.csv" >"$T_DIR/k.check" <<'EOF'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
kills = [r for r in rows if int(float(r["in.x"]) * 1000) % 8 == 0]
rest = [r for r in rows if r not in kills]
print(len(rows), len(kills), sum(r["status"] == "lost" for r in kills),
      sum(r["status"] != "ok" for r in rest),
      sum(r["status"] == "ok" and float(r["y"]) != 2 * float(r["in.x"]) for r in rest))
EOF
read -r n nk nklost nbad nwrong <"$T_DIR/k.check"
t_check "60 rows ($n)" [ "$n" = 60 ]
t_check "some rows kill the worker ($nk)" [ "$nk" -gt 0 ]
t_check "each row that kills its worker is recorded lost ($nklost of $nk)" [ "$nklost" = "$nk" ]
t_check "no other row fails ($nbad do)" [ "$nbad" = 0 ]
t_check "every other row is what the plug-in computes ($nwrong differ)" [ "$nwrong" = 0 ]
# a row that must fly alone waits for a worker to drain, not for the
# other studies to end: the killer study ends while the slow one runs
t_check "the slow study still runs (it is $(t_state "$slow"))" [ "$(t_state "$slow")" = running ]
t_client --json status "$slow" >"$T_DIR/slow.status"
t_check "no row of the slow study failed beside the crashes" \
    grep -q '"rows_failed":[[:space:]]*0[,}]' "$T_DIR/slow.status"
t_client cancel "$slow" >/dev/null
t_check "the slow study is cancelled" [ "$(t_state "$slow")" = cancelled ]
t_done
