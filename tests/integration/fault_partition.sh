#!/bin/sh
# fault_partition.sh - one worker host in its own network namespace (ip
# netns + a veth pair, made here; the broker's worker endpoint is bound to
# the test's own veth address 10.213.X.1), the other on the host. The
# namespaced worker's link is cut for 10 s mid-study: its rows are re-queued
# within heartbeat x liveness (the study completes while the link is still
# down), and when the link returns the worker reconnects and its late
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

rows=4000; dt=0.002
# long mode: the same (the check that the cut-off rows were re-queued needs
# the rest of the study to fit in the 10 s cut)
r_spec "$R_DIR/part.json" part "$rows" 41 "$dt"
r_must "undisturbed reference run completes" r_reference ref "$R_DIR/part.json" 300

# the worker endpoint on the test's veth address (an explicit, logged
# non-loopback bind); clients stay on loopback
ep=$R_DIR/part.endpoints
"$TSIMOA_BIN/tsimoa-broker" --clients 'tcp://127.0.0.1:*' --workers "tcp://$sub.1:*" \
    --db "$R_DIR/part.db" --endpoints-file "$ep" >>"$R_DIR/part-broker.log" 2>&1 &
R_BROKER_PID=$!
R_PIDS="$R_PIDS $R_BROKER_PID"
i=0
while [ ! -s "$ep" ] && kill -0 $R_BROKER_PID 2>/dev/null && [ $i -lt 200 ]; do sleep 0.05; i=$((i + 1)); done
R_CLIENTS=$(sed -n 's/^clients=//p' "$ep")
R_WORKERS=$(sed -n 's/^workers=//p' "$ep")
[ -n "$R_WORKERS" ] || { r_fail "broker binds its worker endpoint on $sub.1"; exit 1; }
r_check "the broker logs at start that $R_WORKERS is not loopback-only" \
    grep -qiE "other hosts|not loopback|beyond loopback" "$R_DIR/part-broker.log"
ip netns exec "$ns" "$TSIMOA_BIN/tsimoa-worker" --broker "$R_WORKERS" -n 1 \
    >>"$R_DIR/part-nsworker.log" 2>&1 &
nsw=$!
R_PIDS="$R_PIDS $nsw"
r_start_workers part 1
id=$(r_submit "$R_DIR/part.json")
i=0
while [ "$(r_field "$id" rows_done)" = 0 ] && [ $i -lt 100 ]; do sleep 0.1; i=$((i + 1)); done
sleep 0.5
ip link set "$host_if" down
cut_at=$(date +%s)
r_diag "link cut at $(r_field "$id" rows_done) of $rows rows done"
done_during_cut=0
while [ $(($(date +%s) - cut_at)) -lt 10 ]; do
    [ "$(r_state "$id")" = done ] && { done_during_cut=1; break; }
    sleep 0.2
done
r_diag "study state $(r_state "$id") after $(($(date +%s) - cut_at)) s of partition"
while [ $(($(date +%s) - cut_at)) -lt 10 ]; do sleep 0.2; done
ip link set "$host_if" up
r_check "the cut-off worker's rows were re-queued: the study completed during the 10 s cut" \
    [ "$done_during_cut" -eq 1 ]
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
r_check "rows identical to the undisturbed run" cmp -s "$R_DIR/ref.csv" "$R_DIR/part.csv"
r_stop "$nsw"
r_stop "$R_WORKER_PID"
r_stop "$R_BROKER_PID"
[ "$R_FAILED" -eq 0 ]
