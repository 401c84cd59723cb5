#!/bin/sh
# hostile_fire.sh - the hostile-message corpus (tests/tools/hostile.c) fired
# at a running broker while a study runs: 1000 frames for every message
# type from a client and from a worker (every mutation kind about 70 times
# a type, forged results among the worker's), and 5-frame messages; long
# mode: 20 000 a type, plus a 50 MB spec and 100 MB frames. Every client
# frame gets an error reply, no hostile worker gets a job, the broker never
# crashes, its VmRSS stays bounded, and the study running meanwhile gives
# rows identical to an undisturbed run.
#
# The study is running throughout the firing by construction: its workers
# are stopped (SIGSTOP) before it is submitted, so its first jobs go to
# them and nothing can finish it until they are continued after the
# corpus; forged results for its rows and jobs arrive while they are
# leased or waiting again. The corpus is generated from fixed seeds, so
# every run fires the same frames.
. tests/integration/reliability_lib.inc
r_need_server
hostile=$R_TOOLS/hostile
[ -x "$hostile" ] || r_skip_all "tests/tools/hostile not built (needs proto/proto.h)"
rows=2000; per=1000; big=""
[ "$TSIMOA_MODE" = long ] && { rows=20000; per=20000; big=--big; }
r_spec "$R_DIR/victim.json" victim "$rows" 51
r_must "undisturbed reference run completes" r_reference ref "$R_DIR/victim.json" 600

r_must "broker starts" r_start_broker hostile
r_start_workers hostile 2
i=0
until r_client ping 2>/dev/null | grep -q ' 2 workers'; do
    i=$((i + 1)); [ $i -lt 600 ] || break; sleep 0.1
done
r_must "both worker children are connected" r_client ping
kids=$(r_children "$R_WORKER_PID")
kill -STOP "$R_WORKER_PID" $kids
r_diag "worker host $R_WORKER_PID and children $(echo $kids) stopped (SIGSTOP)"
id=$(r_submit "$R_DIR/victim.json")
r_must "victim study submitted ($id)" [ -n "$id" ]
i=0
until [ "$(r_state "$id")" = running ] || [ $i -ge 600 ]; do sleep 0.1; i=$((i + 1)); done
r_must "the study is running (jobs sent to the stopped workers)" [ "$(r_state "$id")" = running ]
rss0=$(r_rss "$R_BROKER_PID")
( peak=0; while kill -0 "$R_BROKER_PID" 2>/dev/null; do
      r=$(r_rss "$R_BROKER_PID"); [ "${r:-0}" -gt "$peak" ] && { peak=$r; echo "$peak" >"$R_DIR/peak"; }
      sleep 0.1; done ) &
mon=$!
R_PIDS="$R_PIDS $mon"
"$hostile" fire --side client --per-type "$per" --seed 1 --spec "$R_DIR/victim.json" $big \
    --endpoint "$R_CLIENTS" >"$R_DIR/hostile-client.out" 2>&1
crc=$?
"$hostile" fire --side worker --per-type "$per" --seed 2 $big --endpoint "$R_WORKERS" \
    >"$R_DIR/hostile-worker.out" 2>&1
wrc=$?
sed 's/^/# /' "$R_DIR/hostile-client.out" "$R_DIR/hostile-worker.out"
r_check "every hostile client frame got an error reply" [ "$crc" -eq 0 ]
r_check "no job handed to a hostile worker that never said ready" [ "$wrc" -eq 0 ]
r_check "broker still running after the corpus" kill -0 "$R_BROKER_PID"
r_check "broker answers ping" r_client ping
st=$(r_state "$id")
done_rows=$(r_field "$id" rows_done)
untouched() { [ "$st" = running ] && [ "${done_rows:-x}" = 0 ]; }
r_check "the study was running throughout the corpus ($st, ${done_rows:-?} of $rows rows stored)" \
    untouched
kill -CONT $kids "$R_WORKER_PID"
st=$(r_wait "$id" 600)
r_check "the study completes once its workers go on ($st)" [ "$st" = done ]
r_rows "$id" "$R_DIR/victim.csv"
r_diag "victim: $(r_status_counts "$R_DIR/victim.csv")"
r_check "its rows are identical to an undisturbed run (forged results ignored)" \
    r_same "$R_DIR/ref.csv" "$R_DIR/victim.csv"
rss1=$(r_rss "$R_BROKER_PID")
peak=$(cat "$R_DIR/peak" 2>/dev/null || echo 0)
r_diag "broker VmRSS: start $rss0 kB, peak $peak kB, end $rss1 kB"
if grep -q __asan_init "$TSIMOA_BIN/tsimoa-broker" 2>/dev/null; then
    # AddressSanitizer keeps freed memory in quarantine and adds shadow
    # memory: VmRSS says nothing about the broker's own use there
    r_skip "broker memory bounded: not judged under ASan (peak $peak kB)"
    r_skip "no growth left behind: not judged under ASan (end $rss1 kB)"
else
    r_check "broker memory bounded: peak VmRSS $peak kB < 512 MiB" [ "$peak" -lt 524288 ]
    r_check "no growth left behind: end VmRSS $rss1 kB < start + 64 MiB" [ "$rss1" -lt $((rss0 + 65536)) ]
fi
kill "$mon" 2>/dev/null
r_stop "$R_WORKER_PID"
r_stop "$R_BROKER_PID"
[ "$R_FAILED" -eq 0 ]
