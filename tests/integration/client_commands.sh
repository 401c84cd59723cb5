#!/bin/sh
# client_commands.sh - the client's server commands against a real broker
# and workers: ping, submit --wait, status, list, results (text, --rows,
# --csv, --json), cancel, unknown ids, a study the broker refuses.
. "$(dirname "$0")/worker_lib.inc"

t_start_broker cm
t_check "the broker is up" [ -n "$T_CLIENTS" ]
t_start_workers cm 2
t_client ping >"$T_DIR/out"
t_check "ping answers (exit $?)" grep -q "pong from" "$T_DIR/out"

t_spec_l27 "$T_DIR/l27.json" it-cmd-l27
t_client submit "$T_DIR/l27.json" --wait >"$T_DIR/out" 2>&1
rc=$?
t_check "submit --wait exits 0 when the study is done (got $rc)" [ $rc -eq 0 ]
t_check "submit prints the id" grep -q "as study [0-9]" "$T_DIR/out"
t_check "plain progress lines (not a terminal)" grep -q "done 27/27 rows" "$T_DIR/out"
id=$(sed -n 's/.* as study \([0-9]*\).*/\1/p' "$T_DIR/out")
t_need "$id" "the L27 study is accepted (see the broker log)"

t_client status "$id" >"$T_DIR/out"
t_check "status shows done 27/27" grep -q "done 27/27 rows (0 failed)" "$T_DIR/out"
t_client list >"$T_DIR/out"
t_check "list shows the study" grep -q "it-cmd-l27" "$T_DIR/out"
# a model name longer than the column (lifesat_edl) widens it: the names
# stay in one column under "name"
printf '{ "name": "it-cmd-edl", "kind": "single", "model": "lifesat_edl" }\n' >"$T_DIR/edl.json"
t_client submit "$T_DIR/edl.json" >/dev/null 2>&1
t_client list >"$T_DIR/out"
t_check "list keeps its columns with a long model name ($(tr '\n' '|' <"$T_DIR/out"))" \
    awk 'NR == 1 { c = index($0, " name") + 1 } /it-cmd-/ { n++; if (index($0, "it-cmd-") != c) bad = 1 }
         END { exit !(c > 1 && n == 2 && !bad) }' "$T_DIR/out"
t_client results "$id" >"$T_DIR/out"
t_check "results exits 0 with the state line" grep -q "study $id it-cmd-l27: done" "$T_DIR/out"
if [ -w /dev/full ]; then
    # a full disk: the output is not written, and the exit status says so
    t_client results "$id" >/dev/full 2>"$T_DIR/err"; rc=$?
    t_check "results to a full disk exits 2 and says so (got $rc)" \
        sh -c "[ $rc -eq 2 ] && grep -q 'writing the output' '$T_DIR/err'"
    t_client results "$id" --csv >/dev/full 2>"$T_DIR/err"; rc=$?
    t_check "results --csv to a full disk exits 2, saying so once (got $rc: $(cat "$T_DIR/err"))" \
        sh -c "[ $rc -eq 2 ] && grep -q 'writing the CSV: No space left on device' '$T_DIR/err' &&
               [ \$(wc -l <'$T_DIR/err') -eq 1 ]"
    t_client results "$id" --rows --json >/dev/full 2>"$T_DIR/err"; rc=$?
    t_check "results --rows --json to a full disk exits 2, saying so once (got $rc: $(cat "$T_DIR/err"))" \
        sh -c "[ $rc -eq 2 ] && grep -q 'writing the JSON: No space left on device' '$T_DIR/err' &&
               [ \$(wc -l <'$T_DIR/err') -eq 1 ]"
    for a in --help --version; do
        "$TSIMOA_BIN/tsimoa" $a >/dev/full 2>"$T_DIR/err"; rc=$?
        t_check "tsimoa $a to a full disk exits 2 and says so (got $rc)" \
            sh -c "[ $rc -eq 2 ] && grep -q 'writing the output' '$T_DIR/err'"
    done
    t_client export "$id" --sqlite /dev/full 2>"$T_DIR/err"; rc=$?
    t_check "export --sqlite to a full disk exits 2 (got $rc)" \
        sh -c "[ $rc -eq 2 ] && grep -q 'disk is full' '$T_DIR/err'"
fi
t_client results "$id" --rows >"$T_DIR/out"
t_check "results --rows lists 27 rows" [ "$(grep -c '^ *[0-9]\+  ok ' "$T_DIR/out")" -eq 27 ]
t_client results "$id" --csv >"$T_DIR/csv"
t_check "results --csv: a header and 27 rows" [ "$(wc -l <"$T_DIR/csv")" -eq 28 ]
t_check "the CSV names inputs and outputs" grep -q "^row,status,reason,.*mass.*,latitude" "$T_DIR/csv"
t_client results "$id" --rows --json >"$T_DIR/json"
t_check "results --json has 27 rows with inputs and outputs" \
    [ "$(grep -c '"inputs"' "$T_DIR/json")" -eq 27 -a "$(grep -c '"outputs"' "$T_DIR/json")" -eq 27 ]

# a long study to cancel
t_spec_mc "$T_DIR/big.json" it-cmd-cancel 200000 5 0.05
big=$(t_submit "$T_DIR/big.json")
t_need "$big" "the long study is accepted"
t_client cancel "$big" >"$T_DIR/out"
rc=$?
t_check "cancel exits 0 (got $rc)" [ $rc -eq 0 ]
t_check "the study is cancelled" [ "$(t_state "$big")" = cancelled ]
t_client status "$big" --watch >/dev/null
rc=$?
t_check "status --watch of a cancelled study exits 1 (got $rc)" [ $rc -eq 1 ]
t_client status "$big" >"$T_DIR/out"
rc=$?
t_check "status of a cancelled study exits 1 (got $rc)" [ $rc -eq 1 ]
t_check "... and prints its state" grep -q "cancelled" "$T_DIR/out"
t_client results "$big" >"$T_DIR/out"
rc=$?
t_check "results of a cancelled study exits 1 (got $rc)" [ $rc -eq 1 ]
t_check "... and prints its state" grep -q "study $big it-cmd-cancel: cancelled" "$T_DIR/out"
t_client status "$id" >/dev/null
rc=$?
t_check "status of a done study exits 0 (got $rc)" [ $rc -eq 0 ]
# nothing to cancel: a done study stays done and says so (exit 1); one
# already cancelled is cancelled, as asked (exit 0)
t_client cancel "$id" >"$T_DIR/out" 2>"$T_DIR/err"
rc=$?
t_check "cancel of a done study exits 1 (got $rc)" [ $rc -eq 1 ]
t_check "... prints its state" grep -q "study $id it-cmd-l27: done" "$T_DIR/out"
t_check "... and says there was nothing to cancel" \
    grep -q "study $id had already ended (done): nothing to cancel" "$T_DIR/err"
t_check "... and the study is still done" [ "$(t_state "$id")" = done ]
t_client --json cancel "$id" >"$T_DIR/out" 2>/dev/null
rc=$?
t_check "cancel --json of a done study exits 1 too (got $rc)" \
    sh -c "[ $rc -eq 1 ] && grep -q '\"state\":[[:space:]]*\"done\"' '$T_DIR/out'"
t_client cancel "$big" >"$T_DIR/out" 2>"$T_DIR/err"
rc=$?
t_check "cancel of a cancelled study exits 0 (got $rc), quietly" \
    sh -c "[ $rc -eq 0 ] && [ ! -s '$T_DIR/err' ] && grep -q cancelled '$T_DIR/out'"

t_client status 987654 2>"$T_DIR/err"
rc=$?
t_check "an unknown id exits 1 (got $rc)" [ $rc -eq 1 ]
t_check "... and says so" grep -q "has no study 987654" "$T_DIR/err"
t_client --json status 987654 >"$T_DIR/out" 2>/dev/null
t_check "... as 'unknown' in JSON" grep -q '"state":[[:space:]]*"unknown"' "$T_DIR/out"

echo '{"name": "bad", "kind": "mc", "model": "lifesat", "design": {"samples": 0, "seed": 1}}' >"$T_DIR/bad.json"
t_client submit "$T_DIR/bad.json" 2>"$T_DIR/err"
rc=$?
t_check "a bad spec is refused by the client's own check: exit 2 (got $rc)" [ $rc -eq 2 ]
t_check "... naming the file and the field" grep -q "bad.json: factors is missing" "$T_DIR/err"
# a spec the broker's configured limit refuses (max_rows_per_study, 10^7 by
# default) is the broker's to judge
t_spec_mc "$T_DIR/huge.json" it-cmd-huge 20000000 1
t_client submit "$T_DIR/huge.json" 2>"$T_DIR/err"
rc=$?
t_check "a study the broker refuses exits 4 (got $rc)" [ $rc -eq 4 ]
t_check "... with the broker's message" grep -q "refused the submit request.*max_rows_per_study" "$T_DIR/err"
# a spec is one message: over 64 MiB no broker takes it, refused here; one
# of 17 MB is this broker's to judge (max_msg_bytes, 16 MiB by default):
# both name the size, the limit and the fix
t_spec_mc "$T_DIR/small.json" it-cmd-pad 10 1
s_pad() { { printf '{"description":"'; head -c "$1" /dev/zero | tr '\0' x; printf '",'
            tail -c +2 "$T_DIR/small.json"; } >"$2"; }
s_pad 67200000 "$T_DIR/pad65.json"
sz=$(wc -c <"$T_DIR/pad65.json")
t_client submit "$T_DIR/pad65.json" 2>"$T_DIR/err"
rc=$?
t_diag "a $sz-byte spec: exit $rc: $(head -n 1 "$T_DIR/err")"
t_check "a spec over 64 MiB is refused by the client (exit $rc), naming its size, 64 MiB and the fix" \
    sh -c "[ $rc -eq 2 ] && grep -q 'pad65.json is $sz bytes, more than 67108864 bytes (64 MiB)' '$T_DIR/err' &&
           grep -q 'max_msg_bytes' '$T_DIR/err' && grep -q 'split the study' '$T_DIR/err'"
s_pad 17000000 "$T_DIR/pad17.json"
sz=$(wc -c <"$T_DIR/pad17.json")
t_client submit "$T_DIR/pad17.json" 2>"$T_DIR/err"
rc=$?
t_diag "a $sz-byte spec: exit $rc: $(tail -n 1 "$T_DIR/err")"
t_check "a 17 MB spec is sent and refused by the broker's max_msg_bytes (exit $rc)" \
    sh -c "[ $rc -eq 4 ] && grep -q 'refused the submit request.*exceeds the limit' '$T_DIR/err'"
t_check "... then the size and the fix: raise max_msg_bytes (at most 64 MiB) or split the study" \
    grep -q "pad17.json is $sz bytes, more than the broker's max_msg_bytes allows: raise max_msg_bytes in its broker.conf (default 16 MiB, at most 64 MiB) and restart it, or split the study" "$T_DIR/err"
rm -f "$T_DIR/pad65.json" "$T_DIR/pad17.json"
t_client ping >"$T_DIR/ping" 2>&1
rc=$?
t_check "the broker keeps serving (ping: exit $rc)" [ $rc -eq 0 ]
t_done
