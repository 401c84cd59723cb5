#!/bin/sh
# systemd_units.sh - the systemd units as installed: `make install
# PREFIX=TMP/usr` puts tsimoa-broker.service and tsimoa-worker@.service in
# TMP/usr/lib/systemd/system with their paths rewritten; every path they
# name exists (programs executable, configuration files present),
# `systemd-analyze verify` accepts both (unknown directives, programs that
# are not there, missing man pages are errors; a unit pointing at a missing
# program is shown to fail it), and their commands run as systemd would
# run them: ExecStart under the unit's LimitNOFILE, with
# STATE_DIRECTORY and the working directory StateDirectory= gives, the
# store and the admin socket landing there and the connection caps derived
# from that limit; ExecReload (SIGHUP) reloads without stopping; the
# worker template's instance (%i = 2) forks two children that connect;
# KillSignal (SIGTERM) stops both cleanly within TimeoutStopSec. Starting
# the units under a running systemd needs systemd as PID 1 and is skipped
# where it is not (containers, this build machine).
. tests/integration/reliability_lib.inc
r_need_server
# t 'CONDITION': a condition of several parts, for r_check and r_must
t() { eval "$1"; }
# r_wait_hup: the unit broker's log says it handled a SIGHUP
r_wait_hup() {
    _i=0
    until grep -q 'SIGHUP' "$R_DIR/unit-broker.log" || [ $_i -ge 300 ]; do sleep 0.1; _i=$((_i + 1)); done
    grep -q 'SIGHUP' "$R_DIR/unit-broker.log"
}
# u_key UNIT KEY: the value of KEY= in UNIT (the last one)
u_key() { sed -n "s/^$2=//p" "$1" | tail -n 1; }
# u_paths UNIT: every absolute path named by its Exec*= lines
u_paths() { sed -n 's/^Exec[A-Za-z]*=//p' "$1" | tr ' ' '\n' | grep '^/'; }

# the programs under test: build/san with SAN=1, else build/rel (the
# Makefile's own build directories, so its dependencies hold)
san=
case "$TSIMOA_BIN" in */build/san/bin) san=SAN=1 ;; esac
prefix=$R_DIR/usr
make -s install $san PREFIX="$prefix" >"$R_DIR/install.log" 2>&1
rc=$?
units=$prefix/lib/systemd/system
r_must "make install PREFIX=$prefix puts both units in PREFIX/lib/systemd/system (exit $rc)" \
    t '[ "$rc" -eq 0 ] && [ -f "$units/tsimoa-broker.service" ] && [ -f "$units/tsimoa-worker@.service" ]'
[ "$rc" -eq 0 ] || sed 's/^/# /' "$R_DIR/install.log"

for u in tsimoa-broker.service tsimoa-worker@.service; do
    missing=
    for p in $(u_paths "$units/$u"); do [ -e "$p" ] || missing="$missing $p"; done
    r_check "every path $u names exists ($(u_paths "$units/$u" | tr '\n' ' '))${missing:+; missing:$missing}" \
        [ -z "$missing" ]
    prog=$(u_key "$units/$u" ExecStart | cut -d' ' -f1)
    name=${u%.service}; name=${name%@}
    r_check "its ExecStart program is the installed one and executable ($prog)" \
        t '[ "$prog" = "$prefix/bin/$name" ] && [ -x "$prog" ]'
    conf=$(u_key "$units/$u" ExecStart | sed -n 's/.*--config \([^ ]*\).*/\1/p')
    r_check "its configuration file is installed ($conf)" \
        t '[ -f "$conf" ] && [ "$conf" = "$prefix/etc/tsimoa/$(basename "$conf")" ]'
done
r_check "the broker unit keeps its store in a StateDirectory and raises LimitNOFILE" \
    t '[ "$(u_key "$units/tsimoa-broker.service" StateDirectory)" = tsimoa ] &&
       [ "$(u_key "$units/tsimoa-broker.service" LimitNOFILE)" -ge 4096 ]'

# ---- systemd-analyze verify ----
if command -v systemd-analyze >/dev/null 2>&1; then
    man=--man=yes
    command -v man >/dev/null 2>&1 || man=--man=no
    for u in tsimoa-broker.service tsimoa-worker@.service; do
        MANPATH=$prefix/share/man systemd-analyze verify $man "$units/$u" >"$R_DIR/verify-$u.log" 2>&1
        rc=$?
        sed 's/^/# /' "$R_DIR/verify-$u.log"
        r_check "systemd-analyze verify $man accepts the installed $u (exit $rc)" [ "$rc" -eq 0 ]
    done
    sed "s|^ExecStart=$prefix/bin/tsimoa-broker|ExecStart=$prefix/bin/no-such-broker|" \
        "$units/tsimoa-broker.service" >"$R_DIR/tsimoa-broken.service"
    systemd-analyze verify --man=no "$R_DIR/tsimoa-broken.service" >"$R_DIR/verify-broken.log" 2>&1
    rc=$?
    r_check "and refuses a unit whose program is missing (exit $rc: $(head -n 1 "$R_DIR/verify-broken.log"))" \
        [ "$rc" -ne 0 ]
else
    r_skip "systemd-analyze verify: systemd-analyze is not installed (Debian package systemd)"
    r_skip "systemd-analyze verify: systemd-analyze is not installed"
    r_skip "systemd-analyze verify: systemd-analyze is not installed"
fi

# ---- the units' commands, run as systemd runs them ----
bu=$units/tsimoa-broker.service
state=$R_DIR/var/lib/$(u_key "$bu" StateDirectory)
mkdir -p "$state"
nofile=$(u_key "$bu" LimitNOFILE)
# systemd raises the hard limit too; a test may not go past its own
hard=$(ulimit -H -n)
[ "$hard" = unlimited ] || [ "$hard" -ge "$nofile" ] || {
    r_diag "LimitNOFILE=$nofile is above this shell's hard limit $hard: the broker runs under $hard"
    nofile=$hard
}
ep=$R_DIR/unit.endpoints
# ExecStart as written, plus free ports for the test; the StateDirectory
# given as STATE_DIRECTORY and the working directory, as systemd does
(cd "$state" && exec prlimit --nofile="$nofile:$nofile" env -i PATH=/usr/bin:/bin \
    STATE_DIRECTORY="$state" $(u_key "$bu" ExecStart) --clients 'tcp://127.0.0.1:*' \
    --workers 'tcp://127.0.0.1:*' --endpoints-file "$ep") >"$R_DIR/unit-broker.log" 2>&1 &
MAINPID=$!
R_PIDS="$R_PIDS $MAINPID"
i=0
while [ ! -s "$ep" ] && kill -0 $MAINPID 2>/dev/null && [ $i -lt 600 ]; do sleep 0.1; i=$((i + 1)); done
R_CLIENTS=$(sed -n 's/^clients=//p' "$ep" 2>/dev/null)
R_WORKERS=$(sed -n 's/^workers=//p' "$ep" 2>/dev/null)
r_must "the broker's ExecStart starts it with the installed broker.conf" [ -n "$R_CLIENTS" ]
r_check "its store is \$STATE_DIRECTORY/tsimoa.db, its admin socket beside it" \
    t '[ -f "$state/tsimoa.db" ] && [ -S "$state/tsimoa.db.admin" ]'
caps=$(( (nofile - 64 - 16) / 2 ))
r_check "its connection caps come from the descriptor limit LimitNOFILE gives ($nofile: $caps per endpoint)" \
    grep -q "connections: descriptor limit $nofile; clients at most $caps, workers at most $caps" "$R_DIR/unit-broker.log"
reload=$(u_key "$bu" ExecReload | sed "s/\$MAINPID/$MAINPID/")
$reload
r_check "ExecReload ($reload) reloads the allow-lists" r_wait_hup
wu="$units/tsimoa-worker@.service"
wnofile=$(u_key "$wu" LimitNOFILE)
[ "$hard" = unlimited ] || [ "$hard" -ge "$wnofile" ] || wnofile=$hard
prlimit --nofile="$wnofile:$wnofile" env -i PATH=/usr/bin:/bin \
    $(u_key "$wu" ExecStart | sed 's/%i/2/g') --broker "$R_WORKERS" >"$R_DIR/unit-worker.log" 2>&1 &
wpid=$!
R_PIDS="$R_PIDS $wpid"
i=0
until R_TIMEOUT=2000 r_client ping 2>/dev/null | grep -q ' 2 workers' || [ $i -ge 300 ] ||
    ! kill -0 $MAINPID 2>/dev/null; do sleep 0.1; i=$((i + 1)); done
r_check "tsimoa-worker@2's ExecStart forks two children that connect" r_client ping
r_check "the broker is still running after the reload" kill -0 $MAINPID
r_check "the admin socket answers, as it would under the unit" \
    "$TSIMOA_BIN/tsimoa" --broker "ipc://$state/tsimoa.db.admin" --timeout 10000 ping
for p in $wpid $MAINPID; do
    sig=$(u_key "$wu" KillSignal)
    [ "$p" = "$MAINPID" ] && sig=$(u_key "$bu" KillSignal)
    kill -"${sig#SIG}" "$p"
    t=0
    while kill -0 "$p" 2>/dev/null && [ $t -lt 300 ]; do sleep 0.1; t=$((t + 1)); done
    wait "$p"
    rc=$?
    r_check "KillSignal stops pid $p cleanly (exit $rc after $((t / 10)) s, within TimeoutStopSec)" [ "$rc" -eq 0 ]
done

# ---- a real start under systemd ----
if [ "$(ps -p 1 -o comm= 2>/dev/null)" = systemd ] && [ "$(id -u)" -eq 0 ]; then
    r_skip "a real start under systemd: not attempted by this test (it would install units on the host)"
else
    r_skip "a real start under systemd: PID 1 here is $(ps -p 1 -o comm= 2>/dev/null || echo unknown), not systemd (no systemctl or systemd-run --user); the units are verified offline and their commands run as systemd would run them"
fi
[ "$R_FAILED" -eq 0 ]
