#!/bin/sh
# delete.sh - studies that have ended: `tsimoa analyze-study ID` (the
# tables of a cancelled study from the rows it stored) and `tsimoa delete
# ID` (the study, its rows and a composite study's children leave the
# store, the freed pages go back to the file system; running studies and
# children alone are refused; a broker stopped before its rows were gone
# finishes the job at its next start). Against a real broker and workers;
# the study to cancel is slowed by its step (dt) and is cancelled once it
# has rows, whatever the machine's speed.
. "$(dirname "$0")/worker_lib.inc"

sq() { sqlite3 -readonly "$T_DIR/dl.db" "$1" 2>/dev/null; }
# wait_for DESCRIPTION SQL WANT: up to 60 s for the store to answer WANT
wait_for() {
    _w=0
    while [ "$(sq "$2")" != "$3" ] && [ $_w -lt 600 ]; do sleep 0.1; _w=$((_w + 1)); done
    t_check "$1" [ "$(sq "$2")" = "$3" ]
}

t_start_broker dl
t_need "$T_CLIENTS" "the broker is up"
t_start_workers dl 2

# a long study, cancelled once it has rows
t_spec_mc "$T_DIR/slow.json" it-del-slow 50000 5 0.02
slow=$(t_submit "$T_DIR/slow.json")
t_need "$slow" "the long study is accepted"
_w=0
while [ "$(t_field "$slow" rows_done)" = 0 ] && [ $_w -lt 600 ]; do sleep 0.1; _w=$((_w + 1)); done
t_client analyze-study "$slow" >/dev/null 2>"$T_DIR/err"
rc=$?
t_check "analyze-study of a running study exits 4 (got $rc)" [ $rc -eq 4 ]
t_check "... saying it is still running" grep -q "is still running" "$T_DIR/err"
t_client delete "$slow" >/dev/null 2>"$T_DIR/err"
rc=$?
t_check "delete of a running study exits 4 (got $rc)" [ $rc -eq 4 ]
t_check "... and says to cancel it first" grep -q "cancel it first (tsimoa cancel $slow)" "$T_DIR/err"
t_client cancel "$slow" >/dev/null
t_check "the long study is cancelled" [ "$(t_state "$slow")" = cancelled ]
got=$(t_field "$slow" rows_done)
t_check "the cancelled study stored some rows ($got)" [ "${got:-0}" -gt 0 ]
t_check "... and has no tables" [ "$(t_client --json results "$slow" | jq -c '.tables')" = null ]

"$TSIMOA_BIN/tsimoa" --broker "$T_CLIENTS" --timeout 120000 analyze-study "$slow" >"$T_DIR/out"
rc=$?
t_check "analyze-study of the cancelled study exits 0 (got $rc)" [ $rc -eq 0 ]
t_check "... and prints its state" grep -q "study $slow it-del-slow: cancelled" "$T_DIR/out"
t_client --json results "$slow" >"$T_DIR/r.json"
t_check "results now has its tables over the $got stored rows" \
    [ "$(jq -c '[.tables.counts.with_result, ([.tables.sections[] | select(.kind == "stats")][0].n)]' "$T_DIR/r.json")" = "[$got,$got]" ]
t_check "the study stays cancelled" [ "$(t_state "$slow")" = cancelled ]
t_check "results of the analysed cancelled study still exits 1" \
    sh -c '! "$TSIMOA_BIN/tsimoa" --broker "$1" results "$2" >/dev/null' _ "$T_CLIENTS" "$slow"

# a done study, deleted: its rows go, the pages go back
t_spec_mc "$T_DIR/mc.json" it-del-mc 60000 7
mc=$(t_submit "$T_DIR/mc.json")
t_need "$mc" "the MC study is accepted"
t_wait "$mc"
t_check "the MC study is done" [ "$(t_state "$mc")" = done ]
# the outputs' bytes, 60000 rows x nout doubles, are in the study's file beside the store
want=$(( 60000 * $(sq "SELECT nout FROM results WHERE study=$mc LIMIT 1") * 8 ))
rows_file=$T_DIR/dl.db.rows/$mc
t_check "the study's outputs are in its file ($(stat -c %s "$rows_file" 2>/dev/null) bytes, want $want)" \
    [ "$(stat -c %s "$rows_file" 2>/dev/null)" = "$want" ]
t_check "the store uses incremental auto_vacuum" [ "$(sq 'PRAGMA auto_vacuum')" = 2 ]
t_client delete "$mc" >"$T_DIR/out"
rc=$?
t_check "delete exits 0 (got $rc)" [ $rc -eq 0 ]
t_check "... and says so" grep -q "study $mc deleted" "$T_DIR/out"
t_client status "$mc" >/dev/null 2>&1
t_check "the deleted study is unknown" [ $? -eq 1 ]
t_check "list no longer shows it" sh -c '! "$TSIMOA_BIN/tsimoa" --broker "$1" list | grep -q it-del-mc' _ "$T_CLIENTS"
wait_for "its result chunks are removed from the store" "SELECT count(*) FROM results WHERE study=$mc" 0
wait_for "the free pages are handed back (freelist empty)" "PRAGMA freelist_count" 0
t_check "its file is removed: the space is given back" [ ! -e "$rows_file" ]
t_check "its line and analysis are gone" \
    [ "$(sq "SELECT (SELECT count(*) FROM studies WHERE id=$mc) + (SELECT count(*) FROM analyses WHERE study=$mc)")" = 0 ]
t_check "the other study's rows are kept ($got)" t_eq "$(sq "SELECT sum(n) FROM results WHERE study=$slow")" "$got"

# a composite study: a child alone is refused, the parent takes its children
camp=$(t_submit conf/studies/sec43_oat.json)
t_need "$camp" "the campaign is accepted"
t_wait "$camp"
child=$(t_client --json list | jq -r --arg p "$camp" '[.[] | select(.parent == $p) | .id][0]')
t_client delete "$child" >/dev/null 2>"$T_DIR/err"
rc=$?
t_check "delete of a campaign's child exits 4 (got $rc)" [ $rc -eq 4 ]
t_check "... naming its parent" grep -q "part of composite study $camp" "$T_DIR/err"
t_client analyze-study "$camp" >/dev/null 2>"$T_DIR/err"
t_check "analyze-study of a composite parent is refused" grep -q "no rows of its own" "$T_DIR/err"
t_client delete "$camp" >/dev/null
t_check "delete of the campaign exits 0" [ $? -eq 0 ]
t_check "its children are gone with it" \
    [ "$(t_client --json list | jq --arg p "$camp" '[.[] | select(.parent == $p)] | length')" = 0 ]
wait_for "... and their rows" "SELECT count(*) FROM results WHERE study > $mc" 0

# rows left behind by a broker stopped mid-reclaim are removed at start
t_spec_mc "$T_DIR/mc2.json" it-del-left 5000 9
left=$(t_submit "$T_DIR/mc2.json")
t_wait "$left"
t_stop "$T_WORKER_PID"
t_stop "$T_BROKER_PID"
sqlite3 "$T_DIR/dl.db" "DELETE FROM studies WHERE id=$left; DELETE FROM analyses WHERE study=$left"
t_check "a study line removed with its rows still stored" [ "$(sq "SELECT sum(n) FROM results WHERE study=$left")" = 5000 ]
t_start_broker dl
wait_for "the restarted broker removes them" "SELECT count(*) FROM results WHERE study=$left" 0
t_check "the store passes its integrity check" [ "$(sq 'PRAGMA integrity_check')" = ok ]
t_client delete 987654 >/dev/null 2>&1
t_check "delete of an unknown id exits 1" [ $? -eq 1 ]
t_done
