#!/bin/sh
# netns_hosts.sh - three hosts on one machine: a broker host and two worker
# hosts, each its own network namespace (ip netns, made here), joined by
# two veth links of the test's own addresses 10.214.X.0/30, with CurveZMQ
# on: the broker binds its worker endpoint on all of its host's addresses
# with an allow-list of the two workers' keys, each worker host reaches it
# over its own link, and both fly rows of one study; every row is stored
# once and equals an undisturbed run on loopback. A worker with a key the
# broker does not know, on a worker host, gets no job. The client talks to
# the broker on the broker host's loopback. Skipped where network
# namespaces are not permitted.
. tests/integration/reliability_lib.inc
r_need_server
ip netns add "tsh$$b" 2>/dev/null || r_skip_all "ip netns not permitted here"
nb=tsh$$b n1=tsh$$w1 n2=tsh$$w2
a=10.214.$(($$ % 120 * 2 + 1)) b=10.214.$(($$ % 120 * 2 + 2))
net_cleanup() {
    for n in "$nb" "$n1" "$n2"; do ip netns pids "$n" 2>/dev/null | xargs -r kill -KILL 2>/dev/null; done
    for n in "$nb" "$n1" "$n2"; do ip netns del "$n" 2>/dev/null; done
}
trap 'net_cleanup; r_cleanup' EXIT
link() { # NS IFB IFW PREFIX: a veth pair broker host <-> NS, PREFIX.1/30 on the broker host, PREFIX.2 on NS
    ip link add "$2" netns "$nb" type veth peer name "$3" netns "$1" &&
        ip netns exec "$nb" ip addr add "$4.1/30" dev "$2" &&
        ip netns exec "$nb" ip link set "$2" up &&
        ip netns exec "$1" ip addr add "$4.2/30" dev "$3" &&
        ip netns exec "$1" ip link set "$3" up &&
        ip netns exec "$1" ip link set lo up
}
{ ip netns add "$n1" && ip netns add "$n2" && ip netns exec "$nb" ip link set lo up &&
    link "$n1" tshb1 tshw1 "$a" && link "$n2" tshb2 tshw2 "$b"; } 2>"$R_DIR/net.err" ||
    r_skip_all "cannot make veth links between network namespaces here: $(head -n 1 "$R_DIR/net.err")"
r_check "worker host 1 has a route to the broker host over its own link" \
    sh -c "ip netns exec '$n1' ip route get '$a.1' | grep -q tshw1"
r_check "worker host 2 has no route to worker host 1 (separate links)" \
    sh -c "! ip netns exec '$n2' ip route get '$a.2' >/dev/null 2>&1"

k=$R_DIR/keys
mkdir -p "$k"
for n in broker w1 w2 client stranger; do
    "$TSIMOA_BIN/tsimoa" keygen --dir "$k" "$n" >/dev/null || r_fail "keygen $n"
done
cat "$k/w1.pub" "$k/w2.pub" >"$k/workers.allow"
cp "$k/client.pub" "$k/clients.allow"
chmod 600 "$k/workers.allow" "$k/clients.allow"

rows=3000; delay=300
r_spec "$R_DIR/hosts.json" hosts "$rows" 77 1
r_must "undisturbed reference run on loopback completes" r_reference ref "$R_DIR/hosts.json" 300

ep=$R_DIR/hosts.endpoints
ip netns exec "$nb" "$TSIMOA_BIN/tsimoa-broker" --clients 'tcp://127.0.0.1:*' --workers 'tcp://0.0.0.0:*' \
    --db "$R_DIR/hosts.db" --endpoints-file "$ep" --set curve_secret_key="$k/broker.key" \
    --set curve_allow_workers="$k/workers.allow" --set curve_allow_clients="$k/clients.allow" \
    >>"$R_DIR/hosts-broker.log" 2>&1 &
R_BROKER_PID=$!
R_PIDS="$R_PIDS $R_BROKER_PID"
i=0
while [ ! -s "$ep" ] && kill -0 $R_BROKER_PID 2>/dev/null && [ $i -lt 1200 ]; do sleep 0.05; i=$((i + 1)); done
port=$(sed -n 's/^workers=.*:\([0-9]*\)$/\1/p' "$ep")
R_CLIENTS=$(sed -n 's/^clients=//p' "$ep")
[ -n "$port" ] || { r_fail "the broker binds its worker endpoint on all addresses of its host"; exit 1; }
r_ok "the broker host binds tcp://0.0.0.0:$port with CURVE on"
bc() { ip netns exec "$nb" env TSIMOA_KEY="$k/client.key" TSIMOA_BROKER_KEY="$k/broker.pub" \
    "$TSIMOA_BIN/tsimoa" --broker "$R_CLIENTS" --timeout 10000 "$@"; }
wk() { # NS LOG KEY BROKER_IP: a worker host's tsimoa-worker with CURVE
    ip netns exec "$1" "$TSIMOA_BIN/tsimoa-worker" --broker "tcp://$4:$port" -n 1 -v \
        --set curve_secret_key="$k/$3.key" --set curve_broker_key="$k/broker.pub" \
        --set row_delay_us=$delay --set max_rows=500 >>"$R_DIR/$2.log" 2>&1 &
    R_PIDS="$R_PIDS $!"
}
wk "$n1" w1 w1 "$a.1"
wk "$n2" w2 w2 "$b.1"
wk "$n2" stranger stranger "$b.1"
i=0
while [ $i -lt 600 ]; do
    w=$(bc --json ping 2>/dev/null | tr -d ' \t\n' | sed -n 's/.*"workers":\([0-9]*\).*/\1/p')
    [ "${w:-0}" -ge 2 ] && break
    sleep 0.1; i=$((i + 1))
done
r_check "both allowed worker hosts are connected ($w workers)" [ "${w:-0}" -eq 2 ]
id=$(bc submit "$R_DIR/hosts.json" 2>>"$R_DIR/client.log" | sed -n 's/.* as study \([0-9][0-9]*\).*/\1/p' | head -n 1)
r_check "a client on the broker host submits with its key (study $id)" [ -n "$id" ]
t=0
while [ $t -lt 3000 ]; do
    st=$(bc --json status "$id" 2>/dev/null | tr -d ' \t\n' | sed -n 's/.*"state":"\([a-z]*\)".*/\1/p')
    case "$st" in done | failed | cancelled) break ;; esac
    sleep 0.1; t=$((t + 1))
done
r_check "the study is done ($st)" [ "$st" = done ]
rows_of() { sed -n 's/.*study [0-9]*: \([0-9]*\) rows flown.*/\1/p' "$R_DIR/$1.log" | awk '{ s += $1 } END { print s + 0 }'; }
r1=$(rows_of w1); r2=$(rows_of w2); rs=$(rows_of stranger)
r_diag "rows flown: worker host 1 $r1, worker host 2 $r2, the unknown key $rs"
r_check "worker host 1 flew rows over its link ($r1)" [ "$r1" -gt 0 ]
r_check "worker host 2 flew rows over its link ($r2)" [ "$r2" -gt 0 ]
r_check "the worker with an unknown key flew none ($rs)" [ "$rs" -eq 0 ]
bc results "$id" --csv >"$R_DIR/hosts.raw" 2>>"$R_DIR/client.log"
{ head -n 1 "$R_DIR/hosts.raw"; tail -n +2 "$R_DIR/hosts.raw" | sort -t, -k1,1n; } >"$R_DIR/hosts.csv"
stats=$(r_row_stats "$R_DIR/hosts.csv")
r_check "every row once ($stats)" [ "$stats" = "rows $rows distinct $rows duplicates 0" ]
r_check "rows identical to the undisturbed run on loopback" r_same "$R_DIR/ref.csv" "$R_DIR/hosts.csv"
r_check "a client without a key gets no answer from the broker host" \
    sh -c "! ip netns exec '$nb' env -u TSIMOA_KEY -u TSIMOA_BROKER_KEY '$TSIMOA_BIN/tsimoa' --broker '$R_CLIENTS' --timeout 1500 ping >/dev/null 2>&1"
echo "1..$R_N"
[ "$R_FAILED" -eq 0 ]
