#!/bin/sh
# security_reload.sh - SIGHUP reloads the CURVE allow-lists. A broker
# survives SIGHUP (with CURVE off too); the reload logs the keys added and
# removed; a worker whose key was removed loses its connection and its
# jobs at once (a worker that holds jobs and never answers them: the study
# completes on the others long before the job timeout) and its
# reconnection is refused; a client whose key was removed gets no answer
# any more; a real worker whose key was removed says the broker refused
# its key, naming the fix, and reconnects; an allow-list writable by group or others is refused, at a
# reload (the previous lists stay in force) and at start.
. tests/integration/reliability_lib.inc
r_need_server
rogue=$R_TOOLS/rogue
[ -x "$rogue" ] || r_skip_all "tests/tools/rogue not built"
r_quiet() { "$@" >/dev/null 2>&1; }

r_must "a plain broker starts" r_start_broker plain
kill -HUP "$R_BROKER_PID"
sleep 0.5
r_check "it survives SIGHUP" kill -0 "$R_BROKER_PID"
r_check "and says there is nothing to reload" grep -q "CURVE is off" "$R_DIR/plain-broker.log"
r_check "and still answers" r_quiet r_client ping
r_stop "$R_BROKER_PID"

k=$R_DIR/keys
mkdir -p "$k"
for n in broker w1 mute c1 c2; do
    "$TSIMOA_BIN/tsimoa" keygen --dir "$k" "$n" >/dev/null || r_fail "keygen $n"
done
cat "$k/w1.pub" "$k/mute.pub" >"$k/workers.allow"
cat "$k/c1.pub" "$k/c2.pub" >"$k/clients.allow"
chmod 644 "$k/workers.allow" "$k/clients.allow"
mutekey=$(sed -n 's/^public-key *= *//p' "$k/mute.pub")
c2key=$(sed -n 's/^public-key *= *//p' "$k/c2.pub")
curve="--set curve_secret_key=$k/broker.key --set curve_allow_workers=$k/workers.allow --set curve_allow_clients=$k/clients.allow"
# shellcheck disable=SC2086
r_start_broker sec $curve --set job_timeout_ms=600000 --set max_rows_per_job=50 \
    --set first_rows_per_job=50 ||
    { grep -q curve_secret_key "$R_DIR/sec-broker.log" && r_skip_all "no CURVE in this libzmq"; }
log=$R_DIR/sec-broker.log
as() { TSIMOA_KEY=$k/$1.key TSIMOA_BROKER_KEY=$k/broker.pub "$TSIMOA_BIN/tsimoa" --broker "$R_CLIENTS" --timeout 2000 "$2"; }
r_check "client c2 is answered before the reload" r_quiet as c2 ping

export TSIMOA_KEY=$k/c1.key TSIMOA_BROKER_KEY=$k/broker.pub
r_spec "$R_DIR/sec.json" sec 300 81 1
"$rogue" mute --endpoint "$R_WORKERS" --key "$k/mute.key" --broker-key "$k/broker.pub" \
    --seconds 120 >"$R_DIR/mute.out" 2>&1 &
mute=$!
R_PIDS="$R_PIDS $mute"
i=0
until grep -q "worker .* ready" "$log" || [ $i -ge 100 ]; do sleep 0.1; i=$((i + 1)); done
id=$(r_submit "$R_DIR/sec.json")
r_must "study submitted (id $id)" [ -n "$id" ]
i=0
until [ "$(r_state "$id")" = running ] || [ $i -ge 100 ]; do sleep 0.1; i=$((i + 1)); done
r_start_workers w1 1 --set curve_secret_key="$k/w1.key" --set curve_broker_key="$k/broker.pub"
# the honest worker flies all it can; the mute one holds 2 jobs of 50 rows
i=0
until [ "$(r_field "$id" rows_done)" = 200 ] || [ $i -ge 600 ]; do sleep 0.1; i=$((i + 1)); done
r_check "200 of 300 rows done, 100 held by the worker that never answers ($(r_field "$id" rows_done))" \
    [ "$(r_field "$id" rows_done)" = 200 ]

grep -F -v -- "$mutekey" "$k/workers.allow" >"$k/w.tmp" && mv "$k/w.tmp" "$k/workers.allow"
grep -F -v -- "$c2key" "$k/clients.allow" >"$k/c.tmp" && mv "$k/c.tmp" "$k/clients.allow"
chmod 644 "$k/workers.allow" "$k/clients.allow"
kill -HUP "$R_BROKER_PID"
st=$(r_wait "$id" 60)
r_check "the broker survives SIGHUP" kill -0 "$R_BROKER_PID"
r_check "the reload names the removed worker key" grep -F -q -- "workers allow-list: key $mutekey removed" "$log"
r_check "and the removed client key" grep -F -q -- "clients allow-list: key $c2key removed" "$log"
r_check "the reload is summed up" grep -F -q "allow-lists reloaded: workers 1 keys (0 added, 1 removed)" "$log"
r_check "the removed worker lost its jobs at once" grep -q "re-queued.*its key was removed from the allow-list" "$log"
r_check "the study completes long before the job timeout ($st)" [ "$st" = done ]
r_check "300 rows, none failed" [ "$(r_field "$id" rows_done)/$(r_field "$id" rows_failed)" = 300/0 ]
i=0
until grep "ZAP refused" "$log" | grep -F -q -- "key $mutekey" || [ $i -ge 100 ]; do sleep 0.1; i=$((i + 1)); done
r_check "it lost its connection: its reconnection is refused by the new list" \
    sh -c "grep 'ZAP refused' '$log' | grep -F -q -- 'key $mutekey'"
got=0
for n in 1 2 3; do r_quiet as c2 ping && got=$((got + 1)); done
r_check "the removed client gets no answer ($got of 3)" [ "$got" -eq 0 ]
r_check "an allowed client still does" r_quiet as c1 ping

# the honest worker's key removed in turn: its connection is cut, its
# reconnection refused, and the worker says so, naming the fix; the time
# its heartbeat waited on a broker that took no message is no "process
# stopped or starved" (it used to say that and never reconnect)
w1key=$(sed -n 's/^public-key *= *//p' "$k/w1.pub")
: >"$k/workers.allow"
kill -HUP "$R_BROKER_PID"
wlog=$R_DIR/w1-worker.log
i=0
until grep -q "no word from the broker" "$wlog" || [ $i -ge 300 ]; do sleep 0.1; i=$((i + 1)); done
r_check "the broker cuts the worker off" grep -F -q "its key was removed from the allow-list" "$log"
r_check "the worker whose key was removed says the broker refused it, and the fix ($(grep -m1 'no word' "$wlog"))" \
    sh -c "grep -m1 'no word from the broker' '$wlog' | grep -q 'refused this worker.s CURVE key (ZAP status 400): put this host.s public key .* on the broker.s curve_allow_workers list'"
r_check "and does not blame its own process or machine" sh -c "! grep -q 'did not look at the broker' '$wlog'"
# (whether a heartbeat waits out its send timeout before the silence is
# noticed depends on the machine's pace: the message itself is test_wsend's)
r_check "a send the broker took no more does not say EAGAIN's text" \
    sh -c "! grep -q 'Resource temporarily unavailable' '$wlog'"
r_check "its reconnection is refused by ZAP" grep -F -q -- "key $w1key): public key not on the allow-list" "$log"

chmod 664 "$k/workers.allow"
kill -HUP "$R_BROKER_PID"
i=0
until grep -q "writable by its group" "$log" || [ $i -ge 50 ]; do sleep 0.1; i=$((i + 1)); done
r_check "a group-writable allow-list is refused at a reload" grep -q "not reloaded.*writable by its group" "$log"
r_check "the previous lists stay in force" r_quiet as c1 ping
r_stop "$R_BROKER_PID"
r_stop "$R_WORKER_PID"
# shellcheck disable=SC2086
"$TSIMOA_BIN/tsimoa-broker" --db "$R_DIR/sec3.db" --clients 'tcp://127.0.0.1:*' \
    --workers 'tcp://127.0.0.1:*' $curve >"$R_DIR/sec3.log" 2>&1 &
p=$!
i=0
while kill -0 $p 2>/dev/null && [ $i -lt 100 ]; do sleep 0.1; i=$((i + 1)); done
kill -KILL $p 2>/dev/null
wait $p
rc=$?
r_check "and at start: the broker exits ($rc) naming the fix" grep -q "chmod go-w" "$R_DIR/sec3.log"
[ "$R_FAILED" -eq 0 ]
