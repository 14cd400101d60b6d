# Sourced (after lib.sh) by the tests that submit through a real Slurm:
# starts munged, slurmctld and slurmd (Debian's munge and slurm-wlm) on
# localhost with a minimal slurm.conf (no cgroups, no accounting) in
# $work/slurm, exports SLURM_CONF and stops the daemons on exit. Where they
# are not installed or cannot start here (they need root) the test exits 77
# (ctest: skipped) with the reason.
skip() { echo "SKIPPED: $*"; exit 77; }
for program in munged slurmctld slurmd sbatch squeue; do
  command -v "$program" >/dev/null || skip "$program is not installed (apt-get install slurm-wlm munge)"
done
[ "$(id -u)" -eq 0 ] || skip "the Slurm daemons are started as root here, and this is not root"

s="$work/slurm"
mkdir -p "$s/state" "$s/spool" "$s/log"
stop_daemons() {
  for f in "$s"/slurmd.pid "$s"/slurmctld.pid "$s"/munged.pid; do
    [ -f "$f" ] && kill "$(cat "$f")" 2>/dev/null
  done
  sleep 1
  rm -rf "$work"
}
trap stop_daemons EXIT
dd if=/dev/urandom of="$s/munge.key" bs=1024 count=1 2>/dev/null
chmod 400 "$s/munge.key"
munged -f --socket="$s/munge.socket" --key-file="$s/munge.key" --log-file="$s/log/munged.log" \
  --pid-file="$s/munged.pid" --seed-file="$s/munged.seed" \
  || skip "munged did not start: $(tail -n 1 "$s/log/munged.log" 2>/dev/null)"
# Two free TCP ports for slurmctld and slurmd.
read -r port1 port2 < <(python3 -c 'import socket
a=socket.socket(); a.bind(("127.0.0.1",0)); b=socket.socket(); b.bind(("127.0.0.1",0))
print(a.getsockname()[1], b.getsockname()[1])')
host=$(hostname -s)
cat >"$s/slurm.conf" <<CONF
ClusterName=datnavtest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port1
SlurmdPort=$port2
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$s/munge.socket
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
StateSaveLocation=$s/state
SlurmdSpoolDir=$s/spool
SlurmctldPidFile=$s/slurmctld.pid
SlurmdPidFile=$s/slurmd.pid
SlurmctldLogFile=$s/log/slurmctld.log
SlurmdLogFile=$s/log/slurmd.log
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=datnav Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$s/slurm.conf"
slurmctld -f "$SLURM_CONF" || skip "slurmctld did not start: $(tail -n 1 "$s/log/slurmctld.log")"
slurmd -f "$SLURM_CONF" || skip "slurmd did not start: $(tail -n 1 "$s/log/slurmd.log")"
for _ in $(seq 60); do
  sinfo -h -o %T 2>/dev/null | grep -q idle && break
  sleep 1
done
sinfo -h -o %T 2>/dev/null | grep -q idle \
  || skip "the node did not come up within 60 s: $(tail -n 1 "$s/log/slurmctld.log")"
echo "slurm: controller and node up on $host"

