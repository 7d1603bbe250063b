#!/usr/bin/env bash
# Single-node Slurm cluster on this machine, and the sharded-sweep check that runs on it.
#
#   scripts/ci/slurm.sh --selftest            cluster up, a 3-task array with a stub mountopt
#                                             through scripts/slurm/robust-array.sbatch, checks
#                                             the shard files, daemons stopped again
#   scripts/ci/slurm.sh [options]             cluster up, the real sweep as a 3-shard array,
#                                             `mountopt merge` of the shards, a single-process
#                                             `mountopt robust` of the same sweep, comparison
#                                             (exit 1 on mismatch), daemons stopped
#   scripts/ci/slurm.sh --stop                stop daemons a previous --keep run left up
# options:
#   --mountopt PATH   binary (default: target/release/mountopt)
#   --problem FILE    problem file (default: $ROBUST_PROBLEM, else problems/thesis-robust.toml)
#   --samples N       total samples (default 3000)      --seed S   (default 7)
#   --method mc|lhs   (default mc)                       --shards K (default 3)
#   --work DIR        output root (default: a fresh mktemp dir)
#   --keep            leave the daemons running at the end
#
# Idempotent: packages are installed only if missing, the config is rewritten only when it
# changes, and daemons that already answer are reused (and then left running). Daemons
# that this run started are stopped at the end through their pid files, never by name.
# Everything talks over 127.0.0.1 only.
set -euo pipefail

repo=$(cd "$(dirname "$0")/../.." && pwd)
mode=full keep=0
mountopt="$repo/target/release/mountopt"
problem=${ROBUST_PROBLEM:-$repo/problems/thesis-robust.toml}
samples=3000 seed=7 method=mc shards=3 work=""
while (($#)); do
    case $1 in
    --selftest) mode=selftest ;;
    --stop) mode=stop ;;
    --keep) keep=1 ;;
    --mountopt) mountopt=$2; shift ;;
    --problem) problem=$2; shift ;;
    --samples) samples=$2; shift ;;
    --seed) seed=$2; shift ;;
    --method) method=$2; shift ;;
    --shards) shards=$2; shift ;;
    --work) work=$2; shift ;;
    -h | --help) sed -n '2,24p' "$0"; exit 0 ;;
    *) echo "slurm.sh: unknown argument $1" >&2; exit 2 ;;
    esac
    shift
done

log() { echo "[slurm.sh $(date -u +%H:%M:%S)] $*"; }
die() { echo "[slurm.sh] ERROR: $*" >&2; exit 1; }
t0=$(date +%s.%N)
elapsed() { awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN{printf "%.1f", b-a}'; }

node=$(hostname -s)
conf_dir=/etc/slurm
run_dir=/run/slurm
spool=/var/spool/slurm
log_dir=/var/log/slurm
ctld_pid=$run_dir/slurmctld.pid
slurmd_pid=$run_dir/slurmd.pid
munge_pid=/run/munge/munged.pid
started=()

stop_pidfile() { # stop one daemon through its pid file, wait up to 20 s
    local f=$1 name=$2 pid
    [[ -s $f ]] || return 0
    pid=$(cat "$f")
    if kill -0 "$pid" 2>/dev/null; then
        log "stopping $name (pid $pid)"
        kill "$pid" 2>/dev/null || true
        for _ in $(seq 40); do kill -0 "$pid" 2>/dev/null || break; sleep 0.5; done
        kill -0 "$pid" 2>/dev/null && kill -9 "$pid" 2>/dev/null || true
    fi
}
stop_all() { stop_pidfile "$slurmd_pid" slurmd; stop_pidfile "$ctld_pid" slurmctld; stop_pidfile "$munge_pid" munged; }

if [[ $mode == stop ]]; then stop_all; exit 0; fi

# The array tasks run with --chdir="$work": hand them absolute paths.
abspath() { [[ $1 == /* ]] && printf '%s\n' "$1" || printf '%s\n' "$PWD/$1"; }
mountopt=$(abspath "$mountopt")
problem=$(abspath "$problem")

# ---------------------------------------------------------------- packages
need=()
command -v slurmctld >/dev/null || need+=(slurmctld)
command -v slurmd >/dev/null || need+=(slurmd)
command -v sbatch >/dev/null || need+=(slurm-client)
command -v munged >/dev/null || need+=(munge)
command -v jq >/dev/null || need+=(jq)
if ((${#need[@]})); then
    log "installing ${need[*]}"
    # Keep the packages' maintainer scripts from starting services themselves.
    made_policy=0
    if [[ ! -e /usr/sbin/policy-rc.d ]]; then
        printf '#!/bin/sh\nexit 101\n' >/usr/sbin/policy-rc.d
        chmod +x /usr/sbin/policy-rc.d
        made_policy=1
    fi
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
    ((made_policy)) && rm -f /usr/sbin/policy-rc.d
fi
log "packages: slurmd $(dpkg-query -W -f '${Version}' slurmd), munge $(dpkg-query -W -f '${Version}' munge) ($(elapsed) s)"

# ---------------------------------------------------------------- config
mkdir -p "$conf_dir" "$run_dir" "$spool/ctld" "$spool/d" "$log_dir"
cpus=$(nproc)
conf=$(
    cat <<CONF
# Written by scripts/ci/slurm.sh: one-node cluster on this machine, loopback only.
ClusterName=mountopt
SlurmctldHost=$node(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
MailProg=/bin/true
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
SlurmctldPort=6817
SlurmdPort=6818
StateSaveLocation=$spool/ctld
SlurmdSpoolDir=$spool/d
SlurmctldPidFile=$ctld_pid
SlurmdPidFile=$slurmd_pid
SlurmctldLogFile=$log_dir/slurmctld.log
SlurmdLogFile=$log_dir/slurmd.log
SlurmctldTimeout=30
SlurmdTimeout=60
InactiveLimit=0
MinJobAge=300
KillWait=5
Waittime=0
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
)
conf_changed=0
if [[ ! -f $conf_dir/slurm.conf ]] || [[ "$(cat "$conf_dir/slurm.conf")" != "$conf" ]]; then
    printf '%s\n' "$conf" >"$conf_dir/slurm.conf"
    conf_changed=1
    log "wrote $conf_dir/slurm.conf (NodeName=$node CPUs=$cpus)"
fi

# ---------------------------------------------------------------- munge
mkdir -p /etc/munge /run/munge /var/lib/munge /var/log/munge
if [[ ! -s /etc/munge/munge.key ]]; then
    log "creating /etc/munge/munge.key"
    if command -v mungekey >/dev/null; then mungekey --create --keyfile=/etc/munge/munge.key --force
    else dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none; fi
fi
chown munge:munge /etc/munge /etc/munge/munge.key /run/munge /var/lib/munge /var/log/munge
chmod 0700 /etc/munge /var/lib/munge /var/log/munge
chmod 0400 /etc/munge/munge.key
chmod 0755 /run/munge
munge_ok() { munge -n 2>/dev/null | unmunge >/dev/null 2>&1; }
if ! munge_ok; then
    log "starting munged"
    runuser -u munge -- /usr/sbin/munged --pid-file="$munge_pid"
    started+=(munged)
    for _ in $(seq 20); do munge_ok && break; sleep 0.5; done
    munge_ok || die "munged does not answer"
fi

# ---------------------------------------------------------------- slurm daemons
alive() { [[ -s $1 ]] && kill -0 "$(cat "$1")" 2>/dev/null; }
if alive "$ctld_pid" && ((conf_changed)); then stop_pidfile "$slurmd_pid" slurmd; stop_pidfile "$ctld_pid" slurmctld; fi
if ! alive "$ctld_pid"; then
    log "starting slurmctld"
    slurmctld -i
    started+=(slurmctld)
fi
for _ in $(seq 30); do scontrol ping 2>/dev/null | grep -q 'is UP' && break; sleep 1; done
scontrol ping | grep -q 'is UP' || { tail -20 "$log_dir/slurmctld.log" >&2; die "slurmctld not up"; }
if ! alive "$slurmd_pid"; then
    log "starting slurmd"
    slurmd
    started+=(slurmd)
fi

cleanup() {
    local rc=$?
    if ((keep == 0)); then
        local i d
        for ((i = ${#started[@]} - 1; i >= 0; i--)); do # reverse start order
            d=${started[i]}
            case $d in
            slurmd) stop_pidfile "$slurmd_pid" slurmd ;;
            slurmctld) stop_pidfile "$ctld_pid" slurmctld ;;
            munged) stop_pidfile "$munge_pid" munged ;;
            esac
        done
    fi
    log "done in $(elapsed) s (exit $rc)"
}
trap cleanup EXIT

# Wait (bounded: 60 s) until the node is idle (or already running jobs of a reused
# cluster: mix/alloc); resume it if an earlier run left it down or drained.
state=""
for i in $(seq 60); do
    state=$(sinfo -h -N -n "$node" -o %t 2>/dev/null | head -1)
    [[ $state == idle || $state == mix || $state == alloc ]] && break
    if [[ $state == down* || $state == drain* ]] && ((i % 5 == 1)); then
        scontrol update NodeName="$node" State=RESUME 2>/dev/null || true
    fi
    sleep 1
done
[[ $state == idle || $state == mix || $state == alloc ]] || { sinfo -N -l >&2; tail -20 "$log_dir/slurmd.log" >&2; die "node $node is '$state', not up, after 60 s"; }
log "cluster up: $(sinfo -h -o '%P %a %D %t %C') ($(elapsed) s)"

[[ -n $work ]] || work=$(mktemp -d /tmp/mountopt-slurm.XXXXXX)
mkdir -p "$work"
sbatch_script=$repo/scripts/slurm/robust-array.sbatch
last=$((shards - 1))

run_array() { # $1 = binary; the rest of the sweep comes from the variables above
    local t1 t2
    t1=$(date +%s.%N)
    sbatch --wait --array=0-$last --output="$work/slurm-%A_%a.out" --chdir="$work" \
        "$sbatch_script" "$1" "$problem" "$samples" "$seed" "$work" "$method" ||
        { cat "$work"/slurm-*.out >&2 || true; die "array job failed"; }
    t2=$(date +%s.%N)
    array_seconds=$(awk -v a="$t1" -v b="$t2" 'BEGIN{printf "%.1f", b-a}')
}

if [[ $mode == selftest ]]; then
    # A stub mountopt that only records the arguments the sbatch script hands it.
    stub=$work/mountopt-stub
    cat >"$stub" <<'STUB'
#!/usr/bin/env bash
set -eu
out="" shard=""
while (($#)); do case $1 in --out) out=$2; shift ;; --shard) shard=$2; shift ;; esac; shift; done
mkdir -p "$out"
echo "task=$SLURM_ARRAY_TASK_ID shard=$shard host=$(hostname -s)" >"$out/task.txt"
STUB
    chmod +x "$stub"
    problem=/dev/null
    run_array "$stub"
    for i in $(seq 0 "$last"); do
        f=$work/shard-$i/task.txt
        [[ -f $f ]] || die "missing $f"
        grep -q "task=$i shard=$i/$shards " "$f" || die "unexpected $f: $(cat "$f")"
        log "$(cat "$f")"
    done
    log "SELFTEST OK: $shards-task array through sbatch --wait in $array_seconds s"
    exit 0
fi

# ---------------------------------------------------------------- the real sweep
[[ -x $mountopt ]] || die "mountopt binary $mountopt not found (build: cargo build --release)"
[[ -f $problem ]] || die "problem file $problem not found (--problem)"
run_array "$mountopt"
log "array ($shards shards, $samples samples) finished in $array_seconds s"
shard_dirs=()
for i in $(seq 0 "$last"); do shard_dirs+=("$work/shard-$i"); done
"$mountopt" merge "${shard_dirs[@]}" --out "$work/merged"
"$mountopt" robust "$problem" --samples "$samples" --seed "$seed" --method "$method" --out "$work/single"

# Counts, min, max, percentiles and band-violation counts must agree exactly (identical histograms), mean and std
# to rounding (relative 1e-9: merging changes only the order of the moment updates).
jq -n -r --slurpfile m "$work/merged/robust.json" --slurpfile s "$work/single/robust.json" '
  def close(a; b): ((a - b) | fabs) <= 1e-9 * ([(a|fabs), (b|fabs), 1e-300] | max);
  ($m[0]) as $m | ($s[0]) as $s
  | ["samples", $m.samples, $s.samples, ($m.samples == $s.samples)],
    ( range(0; [($m.modes|length), ($s.modes|length)] | max) as $i
      | ($m.modes[$i].frequency_hz // {}) as $a | ($s.modes[$i].frequency_hz // {}) as $b
      | ("mean", "std") as $k
      | ["mode\($i + 1).\($k)", $a[$k], $b[$k], ($a[$k] != null and $b[$k] != null and close($a[$k]; $b[$k]))] ),
    ( range(0; [($m.modes|length), ($s.modes|length)] | max) as $i
      | ($m.modes[$i].frequency_hz // {}) as $a | ($s.modes[$i].frequency_hz // {}) as $b
      | ("min", "max", "p01", "p05", "p50", "p95", "p99") as $k
      | ["mode\($i + 1).\($k)", $a[$k], $b[$k], ($a[$k] != null and $a[$k] == $b[$k])] ),
    ( range(0; [($m.modes|length), ($s.modes|length)] | max) as $i
      | ($m.modes[$i].frequency_hz.capability // {}) as $a | ($s.modes[$i].frequency_hz.capability // {}) as $b
      | ("below", "above") as $k
      | ["mode\($i + 1).band_\($k)", $a[$k], $b[$k], ($a[$k] != null and $a[$k] == $b[$k])] )
  | @tsv' >"$work/compare.tsv"
printf 'quantity\tmerged\tsingle\tok\n' | cat - "$work/compare.tsv" |
    awk -F'\t' '{ printf "%-18s %-22s %-22s %s\n", $1, $2, $3, $4 }'
if grep -q 'false$' "$work/compare.tsv"; then die "merged shards differ from the single-process run ($work)"; fi
log "MATCH: merged $shards shards == single process ($work)"
