# slurm.sh - conf/slurm/tsimoa-workers.sbatch on a one-node Slurm cluster
# that the test starts itself (Debian's slurmctld, slurmd and munge, in its
# own directory, on loopback ports it picks, as root): the batch job's
# worker connects to a real broker, flies a study to the end, and leaves
# the broker when the job is cancelled. Skipped when Slurm is not
# installed (scripts/install-deps installs it) or the test is not root.
. "$(dirname "$0")/worker_lib.inc"

# without TSIMOA_BROKER the script stops at once, naming it (no Slurm needed)
env -u TSIMOA_BROKER sh conf/slurm/tsimoa-workers.sbatch >"$T_DIR/nobroker.out" 2>&1
rc=$?
t_check "without TSIMOA_BROKER the batch script stops at once naming it (exit $rc)" \
    sh -c "[ $rc -ne 0 ] && grep -q TSIMOA_BROKER '$T_DIR/nobroker.out'"

for p in slurmctld slurmd munged sbatch squeue scancel; do
    command -v "$p" >/dev/null 2>&1 || { t_ok "# SKIP $p is not installed (scripts/install-deps installs Slurm)"; t_done; exit 0; }
done
[ "$(id -u)" -eq 0 ] || { t_ok "# SKIP the one-node Slurm cluster needs root"; t_done; exit 0; }
command -v python3 >/dev/null 2>&1 || { t_ok "# SKIP python3 picks the cluster's free ports"; t_done; exit 0; }

S=$T_DIR/slurm
mkdir -p "$S/state" "$S/spool" "$S/log"
free_port() { python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
head -c 1024 /dev/urandom >"$S/munge.key"
chmod 600 "$S/munge.key"
host=$(hostname)
cat >"$S/slurm.conf" <<CONF
ClusterName=tsimoatest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$(free_port)
SlurmdPort=$(free_port)
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$S/munge.sock
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$S/state
SlurmdSpoolDir=$S/spool
SlurmctldPidFile=$S/slurmctld.pid
SlurmdPidFile=$S/slurmd.pid
SlurmctldLogFile=$S/log/slurmctld.log
SlurmdLogFile=$S/log/slurmd.log
ProctrackType=proctrack/pgid
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
SwitchType=switch/none
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
ReturnToService=2
KillWait=30
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=tsimoa Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
SLURM_CONF=$S/slurm.conf
export SLURM_CONF

slurm_stop() {
    [ -n "${job:-}" ] && scancel "$job" 2>/dev/null
    for f in slurmd slurmctld munged; do
        [ -s "$S/$f.pid" ] && kill -TERM "$(cat "$S/$f.pid")" 2>/dev/null
    done
    sleep 1
    for f in slurmd slurmctld munged; do
        [ -s "$S/$f.pid" ] && kill -KILL "$(cat "$S/$f.pid")" 2>/dev/null
    done
}
trap 'slurm_stop; t_cleanup' EXIT

munged --force --socket="$S/munge.sock" --key-file="$S/munge.key" --log-file="$S/log/munged.log" \
    --pid-file="$S/munged.pid" --seed-file="$S/munge.seed" >"$S/log/munged.out" 2>&1
t_check "munged starts" test -s "$S/munged.pid"
slurmctld -i >"$S/log/slurmctld.out" 2>&1
slurmd >"$S/log/slurmd.out" 2>&1
# wait (up to 60 s) for the node to be idle
i=0
until sinfo -h -o '%t' 2>/dev/null | grep -q idle || [ $i -ge 600 ]; do sleep 0.1; i=$((i + 1)); done
t_check "the one-node Slurm cluster is up ($(sinfo -h -o '%P %D %t' 2>/dev/null))" \
    sh -c "sinfo -h -o '%t' | grep -q idle"

t_start_broker slurm || { t_fail "the broker starts"; t_done; exit 1; }
t_ok "the broker starts"
# two CPUs for the job, or the one a single-CPU machine has (a job asking
# for more CPUs than the node has would wait for ever)
cpus=2
[ "$(nproc)" -ge 2 ] || cpus=1
job=$(TSIMOA_BROKER=$T_WORKERS TSIMOA_WORKER=$TSIMOA_BIN/tsimoa-worker \
    sbatch --parsable --export=ALL -c $cpus -o "$T_DIR/slurm-job.log" conf/slurm/tsimoa-workers.sbatch -v)
t_check "sbatch accepts the script (job $job)" test -n "$job"
# the job's worker announces one child per CPU: ping reports them (up to 60 s)
i=0
until [ "$(t_client --json ping 2>/dev/null | sed -n 's/.*"workers":[[:space:]]*\([0-9]*\).*/\1/p')" = $cpus ] || [ $i -ge 600 ]; do
    sleep 0.1; i=$((i + 1))
done
if t_client --json ping | grep -q "\"workers\":[[:space:]]*$cpus"; then
    t_ok "the batch job's worker connects to the broker with one child per CPU Slurm gave it (sbatch -c $cpus)"
else
    t_fail "the batch job's worker connects to the broker"
    sed "s/^/# job: /" "$T_DIR/slurm-job.log" 2>/dev/null | tail -n 20
    t_done
    exit 1
fi
t_spec_l27 "$T_DIR/l27.json" slurm-l27
id=$(t_submit "$T_DIR/l27.json")
t_need "$id" "the study is submitted"
t_wait "$id"
t_check "the study flown by the Slurm job's worker is done" [ "$(t_state "$id")" = done ]
t_check "all 27 rows stored" [ "$(t_field "$id" rows_done)" = 27 ]
scancel "$job"
i=0
while [ -n "$(squeue -h -j "$job" 2>/dev/null)" ] && [ $i -ge 0 ] && [ $i -lt 600 ]; do sleep 0.1; i=$((i + 1)); done
t_check "scancel ends the job" sh -c "[ -z \"\$(squeue -h -j $job 2>/dev/null)\" ]"
i=0
until [ "$(t_client --json ping 2>/dev/null | sed -n 's/.*"workers":[[:space:]]*\([0-9]*\).*/\1/p')" = 0 ] || [ $i -ge 600 ]; do
    sleep 0.1; i=$((i + 1))
done
t_check "the worker left the broker when the job was cancelled" \
    sh -c "'$TSIMOA_BIN/tsimoa' --broker '$T_CLIENTS' --json ping | grep -q '\"workers\":[[:space:]]*0'"
job=
t_done
