#!/bin/sh
# fault_partition.sh - one worker host in its own network namespace (ip
# netns + a veth pair, made here; the broker's worker endpoint is bound to
# the test's own veth address 10.213.X.1), the other on the host. The
# namespaced worker's link is cut mid-study and stays down until the study
# is done: its rows are re-queued within heartbeat x liveness (the study
# completes without it), and when the link returns the worker reconnects and its late
# results are ignored as duplicates (every row once, identical to an
# undisturbed run). Skipped where network namespaces are not permitted.
. tests/integration/reliability_lib.inc
r_need_server
ns=tsrel$$
sub=10.213.$(($$ % 250 + 1))
host_if=tsa$$
ns_if=tsb$$
if ! ip netns add "$ns" 2>/dev/null; then r_skip_all "ip netns not permitted here"; fi
net_cleanup() { ip link del "$host_if" 2>/dev/null; ip netns del "$ns" 2>/dev/null; }
trap 'net_cleanup; r_cleanup' EXIT
ip link add "$host_if" type veth peer name "$ns_if" &&
    ip link set "$ns_if" netns "$ns" &&
    ip addr add "$sub.1/30" dev "$host_if" && ip link set "$host_if" up &&
    ip netns exec "$ns" ip addr add "$sub.2/30" dev "$ns_if" &&
    ip netns exec "$ns" ip link set "$ns_if" up &&
    ip netns exec "$ns" ip link set lo up ||
    r_skip_all "cannot make a veth pair into a network namespace here"

# Both workers are throttled (row_delay_us: each row takes at least 1 ms,
# in sleep): the study lasts at least 4 s after the cut however fast the
# machine, so the cut always comes mid-study with the namespaced worker
# holding a job; the link stays down until the study is done.
rows=8000; delay=1000
r_spec "$R_DIR/part.json" part "$rows" 41 1
r_must "undisturbed reference run completes" r_reference ref "$R_DIR/part.json" 300

# the worker endpoint on the test's veth address (an explicit, logged
# non-loopback bind); clients stay on loopback
ep=$R_DIR/part.endpoints
"$TSIMOA_BIN/tsimoa-broker" --clients 'tcp://127.0.0.1:*' --workers "tcp://$sub.1:*" \
    --db "$R_DIR/part.db" --endpoints-file "$ep" >>"$R_DIR/part-broker.log" 2>&1 &
R_BROKER_PID=$!
R_PIDS="$R_PIDS $R_BROKER_PID"
i=0
while [ ! -s "$ep" ] && kill -0 $R_BROKER_PID 2>/dev/null && [ $i -lt 1200 ]; do sleep 0.05; i=$((i + 1)); done
R_CLIENTS=$(sed -n 's/^clients=//p' "$ep")
R_WORKERS=$(sed -n 's/^workers=//p' "$ep")
[ -n "$R_WORKERS" ] || { r_fail "broker binds its worker endpoint on $sub.1"; exit 1; }
r_check "the broker logs at start that $R_WORKERS is not loopback-only" \
    grep -qiE "other hosts|not loopback|beyond loopback" "$R_DIR/part-broker.log"
ip netns exec "$ns" "$TSIMOA_BIN/tsimoa-worker" --broker "$R_WORKERS" -n 1 \
    --set row_delay_us=$delay --set reconnect_max_ms=2000 >>"$R_DIR/part-nsworker.log" 2>&1 &
nsw=$!
R_PIDS="$R_PIDS $nsw"
r_start_workers part 1 --set row_delay_us=$delay
id=$(r_submit "$R_DIR/part.json")
i=0
while [ "$(r_field "$id" rows_done)" = 0 ] && [ $i -lt 600 ]; do sleep 0.1; i=$((i + 1)); done
ip link set "$host_if" down
cut_at=$(date +%s)
at_cut=$(r_field "$id" rows_done)
r_diag "link cut at $at_cut of $rows rows done"
r_check "the cut came mid-study ($at_cut of $rows rows done)" [ "${at_cut:-$rows}" -lt "$rows" ]
# the link stays down until the study ends: it can only end if the rows
# the cut-off worker held were re-queued (its results cannot arrive)
st_cut=$(r_wait "$id" 300)
r_diag "study $st_cut after $(($(date +%s) - cut_at)) s of partition"
r_check "the cut-off worker's rows were re-queued: the study completed while its link was down ($st_cut)" \
    [ "$st_cut" = done ]
r_check "the broker logged the re-queue" grep -q "re-queued" "$R_DIR/part-broker.log"
ip link set "$host_if" up
st=$(r_wait "$id" 300)
r_check "study completes ($st)" [ "$st" = done ]
# the namespaced worker comes back: two workers connected again
back=0
i=0
while [ $i -lt 150 ]; do
    w=$(r_client --json ping 2>/dev/null | tr -d ' \t\n' | sed -n 's/.*"workers":\([0-9]*\).*/\1/p')
    [ "${w:-0}" -ge 2 ] && { back=1; break; }
    sleep 0.2; i=$((i + 1))
done
r_check "the cut-off worker reconnects after the link returns" [ "$back" -eq 1 ]
r_rows "$id" "$R_DIR/part.csv"
stats=$(r_row_stats "$R_DIR/part.csv")
r_check "late results ignored as duplicates: every row once ($stats)" \
    [ "$stats" = "rows $rows distinct $rows duplicates 0" ]
r_check "rows identical to the undisturbed run" r_same "$R_DIR/ref.csv" "$R_DIR/part.csv"
r_stop "$nsw"
r_stop "$R_WORKER_PID"
r_stop "$R_BROKER_PID"
[ "$R_FAILED" -eq 0 ]
