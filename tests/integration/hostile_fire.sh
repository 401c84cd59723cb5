#!/bin/sh
# hostile_fire.sh - the hostile-message corpus (tests/tools/hostile.c) fired
# at a running broker while a study runs: 10 000 frames for every message
# type from a client and from a worker, and 5-frame messages (long mode:
# 20 000 each, plus a 50 MB spec and 100 MB frames). Every client frame gets an error
# reply, the broker never crashes, its VmRSS stays bounded, and the study
# running meanwhile gives rows identical to an undisturbed run.
. tests/integration/reliability_lib.inc
r_need_server
hostile=$R_TOOLS/hostile
[ -x "$hostile" ] || r_skip_all "tests/tools/hostile not built (needs proto/proto.h)"
rows=40000; cper=10000; wper=10000; big=""
[ "$TSIMOA_MODE" = long ] && { rows=100000; cper=20000; wper=20000; big=--big; }
r_spec "$R_DIR/victim.json" victim "$rows" 51 0.01
r_must "undisturbed reference run completes" r_reference ref "$R_DIR/victim.json" 300

r_must "broker starts" r_start_broker hostile
r_start_workers hostile 2
id=$(r_submit "$R_DIR/victim.json")
rss0=$(r_rss "$R_BROKER_PID")
( peak=0; while kill -0 "$R_BROKER_PID" 2>/dev/null; do
      r=$(r_rss "$R_BROKER_PID"); [ "${r:-0}" -gt "$peak" ] && { peak=$r; echo "$peak" >"$R_DIR/peak"; }
      sleep 0.1; done ) &
mon=$!
R_PIDS="$R_PIDS $mon"
"$hostile" fire --side client --per-type "$cper" --spec "$R_DIR/victim.json" $big \
    --endpoint "$R_CLIENTS" >"$R_DIR/hostile-client.out" 2>&1
crc=$?
"$hostile" fire --side worker --per-type "$wper" $big --endpoint "$R_WORKERS" \
    >"$R_DIR/hostile-worker.out" 2>&1
wrc=$?
sed 's/^/# /' "$R_DIR/hostile-client.out" "$R_DIR/hostile-worker.out"
r_check "every hostile client frame got an error reply" [ "$crc" -eq 0 ]
r_check "no job handed to a hostile worker that never said ready" [ "$wrc" -eq 0 ]
r_check "broker still running after the corpus" kill -0 "$R_BROKER_PID"
r_check "broker answers ping" r_client ping
st=$(r_wait "$id" 300)
r_check "the study running meanwhile completes ($st)" [ "$st" = done ]
r_rows "$id" "$R_DIR/victim.csv"
r_check "its rows are identical to an undisturbed run (forged results ignored)" \
    cmp -s "$R_DIR/ref.csv" "$R_DIR/victim.csv"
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
