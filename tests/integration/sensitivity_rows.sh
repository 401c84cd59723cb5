# The sensitivity section through a real broker and a worker: a sampled
# study's sensitivity on its first rows (analysis.sensitivity_rows), said
# in the tables ("rows_read", "rows_of", a note, the table's title); every
# row by default; a bad value refused at submit with the field named; and
# the figures equal when the study is analysed again from its stored rows.
. "$(dirname "$0")/worker_lib.inc"

command -v jq >/dev/null 2>&1 || { echo "1..0 # SKIP jq is not installed (scripts/install-deps installs it)"; exit 0; }
t_start_broker sens || { t_fail "the broker starts"; t_done; exit 1; }
t_ok "the broker starts"
t_start_workers sens 1

spec() { # FILE NAME ANALYSIS
    cat >"$1" <<EOS
{"name": "$2", "kind": "mc", "model": "sumsq6",
 "factors": [{"name": "x1", "dist": "normal", "sigma": 1}, {"name": "x2", "dist": "normal", "sigma": 2},
             {"name": "x3", "dist": "uniform", "tolerance": 1}],
 "design": {"samples": 3000, "seed": 5}$3}
EOS
}
sens() { # ID FIELD: the field of the sensitivity section of f
    t_client --json results "$1" | jq -r --arg f "$2" \
        '[.tables | .. | objects | select(.kind? == "sensitivity")][0][$f]'
}

spec "$T_DIR/first.json" sens-first ', "analysis": {"sensitivity_rows": 1000}'
id=$(t_submit "$T_DIR/first.json")
t_wait "$id"
t_check "the study with sensitivity_rows 1000 is done" [ "$(t_state "$id")" = done ]
t_check "its sensitivity used the first 1000 rows (n $(sens "$id" n))" [ "$(sens "$id" n)" = 1000 ]
t_check "rows_read 1000 of rows_of 3000" [ "$(sens "$id" rows_read)-$(sens "$id" rows_of)" = 1000-3000 ]
t_check "the report says so in a note" sh -c \
    "'$TSIMOA_BIN/tsimoa' --broker '$T_CLIENTS' --json results '$id' | jq -r '.tables.notes[]?' | grep -q 'sensitivity over the first 1000 of 3000 rows'"
t_client results "$id" >"$T_DIR/first.txt" 2>&1
t_check "the table's title says so" grep -q "Sensitivity of f over 1000 rows of the first 1000 of 3000" "$T_DIR/first.txt"
t_client --json results "$id" | jq -c '[.tables | .. | objects | select(.kind? == "sensitivity")]' >"$T_DIR/s1"
t_client analyze-study "$id" >/dev/null 2>&1
t_client --json results "$id" | jq -c '[.tables | .. | objects | select(.kind? == "sensitivity")]' >"$T_DIR/s2"
t_check "analysed again from the stored rows: the same section" t_same "$T_DIR/s1" "$T_DIR/s2"

spec "$T_DIR/all.json" sens-all ''
id=$(t_submit "$T_DIR/all.json")
t_wait "$id"
t_check "by default every row of a 3000-row study (n $(sens "$id" n))" [ "$(sens "$id" n)" = 3000 ]

spec "$T_DIR/bad.json" sens-bad ', "analysis": {"sensitivity_rows": 2}'
t_client submit "$T_DIR/bad.json" >"$T_DIR/bad.out" 2>&1
rc=$?
t_check "sensitivity_rows 2 is refused at submit (exit $rc)" [ "$rc" -ne 0 ]
t_check "the refusal names the field and what it takes" grep -q 'analysis.sensitivity_rows must be a number of rows from 3 to' "$T_DIR/bad.out"
t_done
