#!/bin/sh
# export_pages.sh - results pages as a header and a binary data frame
# (protocol version 4), from both ends:
# - the bytes users get do not depend on how the rows travel: `results
#   --csv`, `--csv --varying`, `--json --rows` (its rows) and `export
#   --sqlite` (the study's table, .dump) of a study whose rows mostly fail
#   (statuses, reasons, NaN outputs, NaN optional inputs), paged at 70
#   rows, are byte for byte those of the version-3 client (JSON row blocks
#   in base64), kept in tests/integration/data/export/ (mix.* from
#   mix.json, flown as study 1 on a fresh broker);
# - a broker whose pages lie (tests/tools/rogue pages: a data frame 8
#   bytes short, none, two, 8 bytes long, a status byte naming no status,
#   4 000 000 rows announced in a few bytes) gets a clear error from the
#   client (exit 4, what was wrong), never a crash or a partial success;
#   the true page after them exports.
. "$(dirname "$0")/worker_lib.inc"

data=tests/integration/data/export
t_start_broker bits --set max_rows_per_job=70 --set first_rows_per_job=70 --set min_rows_per_job=10
t_need "$T_CLIENTS" "the broker is up"
t_start_workers bits 2
id=$(t_submit "$data/mix.json")
t_need "$id" "the study is accepted"
t_wait "$id"
t_check "the study is study 1 and done (the references' table is study_1)" \
    [ "$id" = 1 -a "$(t_state "$id")" = done ]

t_client results "$id" --csv >"$T_DIR/mix.csv"
t_check "results --csv: the version-3 client's bytes" cmp "$T_DIR/mix.csv" "$data/mix.csv"
t_client results "$id" --csv --varying >"$T_DIR/mix.vary.csv"
t_check "results --csv --varying: the version-3 client's bytes" \
    cmp "$T_DIR/mix.vary.csv" "$data/mix.vary.csv"
t_client results "$id" --json --rows >"$T_DIR/mix.json"
t_check "results --json --rows exits 0" [ $? -eq 0 ]
# lines 2 and 3 are the study's state (rate, elapsed) and its tables
tail -n +4 "$T_DIR/mix.json" >"$T_DIR/mix.rows.json"
t_check "results --json --rows: the version-3 client's rows, byte for byte" \
    cmp "$T_DIR/mix.rows.json" "$data/mix.rows.json"
t_client export "$id" --sqlite "$T_DIR/mix.db"
t_check "export --sqlite exits 0" [ $? -eq 0 ]
if command -v sqlite3 >/dev/null 2>&1; then
    sqlite3 "$T_DIR/mix.db" ".dump study_1" >"$T_DIR/mix.sql"
    t_check "export --sqlite: the version-3 client's table (.dump)" cmp "$T_DIR/mix.sql" "$data/mix.sql"
else
    t_diag "sqlite3 is not installed: the SQLite export is not compared"
fi
t_check "some rows failed, some flew (both kinds of row are compared)" \
    [ "$(grep -c ',skipped_out,' "$T_DIR/mix.csv")" -gt 0 -a "$(grep -c ',ok,' "$T_DIR/mix.csv")" -gt 0 ]

# ---- a broker whose pages lie --------------------------------------------
rogue=$(cd "$TSIMOA_BIN/.." && pwd)/tests/tools/rogue
if [ ! -x "$rogue" ]; then
    t_diag "tests/tools/rogue is not built: the lying broker is not tried"
    t_done
fi
"$rogue" pages --endpoint 'tcp://127.0.0.1:*' --out "$T_DIR/rogue.ep" --seconds 20 \
    >"$T_DIR/rogue.log" 2>&1 &
T_PIDS="$T_PIDS $!"
i=0
while [ ! -s "$T_DIR/rogue.ep" ] && [ $i -lt 200 ]; do sleep 0.05; i=$((i + 1)); done
ep=$(cat "$T_DIR/rogue.ep")
t_need "$ep" "the lying broker is up"
k=0
for why in "the results page's data frame has 16 bytes; 2 inputs x 8 + 1 rows x (0 varying inputs + 1 outputs) x 8 need 24" \
    "needs its data frame (24 bytes)" "2 frames after the header" \
    "the results page's data frame has 32 bytes; .* need 24" \
    "status byte 9 of row position 0 names no entry" "rows.n = 4000000 exceeds the limit"; do
    "$TSIMOA_BIN/tsimoa" --broker "$ep" --timeout 10000 results 1 --csv >"$T_DIR/lie.csv" \
        2>"$T_DIR/lie.err"
    rc=$?
    t_check "lie $k: the client refuses with exit 4 (got $rc)" [ $rc -eq 4 ]
    t_check "lie $k: ... saying what: $why" grep -q "the broker's reply could not be read: .*$why" \
        "$T_DIR/lie.err"
    t_check "lie $k: ... and writes no row" [ ! -s "$T_DIR/lie.csv" ]
    k=$((k + 1))
done
"$TSIMOA_BIN/tsimoa" --broker "$ep" --timeout 10000 results 1 --csv >"$T_DIR/true.csv" 2>"$T_DIR/true.err"
t_check "then a true page exports (exit $?)" \
    [ "$(cat "$T_DIR/true.csv")" = "$(printf 'row,status,reason,in.a,in.b,y\n0,ok,,2,3,0.5')" ]
t_done
