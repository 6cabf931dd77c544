#!/usr/bin/env bash
# lammps_peer.sh: throughput of lithodem against LAMMPS on the same scene, in one run.
#
# The scene is the one of bench/throughput: 10,000 discs in 2D (diameters 0.5-2 mm, 2700
# kg/m^3), settled dense under gravity in a box 0.12 m wide (floor y = 0, side walls x = 0 and
# x = 0.12 m), linear normal spring kn, tangential spring kt = kn/2 with Coulomb friction 0.5,
# no damping, time step 0.2 sqrt(m_min/kn), Verlet skin 0.3 r_min. Both codes read one packing
# file (io/packing_file.hpp; converted to a LAMMPS data file by packing_to_lammps.awk) and use
# LAMMPS's mass convention for 2D spheres (m = 4/3 pi r^3 rho, I = 2/5 m r^2:
# --mass-convention sphere in lithodem), so they integrate the same equations from the same
# state. Each run is 100 warm-up steps (untimed: start-up, first neighbour build, initial
# forces) and then the timed steps; lithodem times its step loop, LAMMPS reports the loop time
# of its second `run`. The two codes are run alternately, R times each, and the medians are
# compared, by wall clock and per second of CPU time (summed over threads or ranks).
#
#     bench/peers/lammps_peer.sh -b build/bench/throughput/throughput
#     bench/peers/lammps_peer.sh -b build/bench/throughput/throughput -r 9 -s 4000 -t "1 2"
#
# Options:
#   -b FILE   lithodem's throughput program (default: build/bench/throughput/throughput)
#   -p FILE   packing file (sphere masses, kn as -k); generated with the throughput program
#             (about 2-4 minutes) when it does not exist (default: <work dir>/dense_10k_sphere.txt)
#   -w DIR    work directory (default: /tmp/lithodem-peers)
#   -r N      timed runs per code and thread count (default 5)
#   -s N      timed steps (default 2000)
#   -t LIST   thread counts / MPI ranks, e.g. "1 2" (default "1 2")
#   -k KN     normal stiffness (N/m, default 1000: with sphere masses it gives overlaps and a
#             time step close to those of discs at 1e6, see docs/performance.md)
#   -y        waiting threads yield the core (OMP_WAIT_POLICY=passive for lithodem,
#             --mca mpi_yield_when_idle 1 for Open MPI): for a machine shared with other work
#   -c N      trajectory check every N steps (default 200; 0: no check run)
#   -a CPUS   pin both codes to these CPUs (taskset -c CPUS), e.g. -a 1 -t 1: on a virtual
#             machine whose CPUs run at different speeds, an unpinned one-thread run lands on
#             either, and the two codes may not get the same one
#
# The check: one more run of each code with the kinetic energy (translational + rotational)
# and the contacts per particle ((touching pairs + touching wall contacts) / particles)
# printed every N steps, side by side. The trajectories are not bit-identical (the codes
# differ in rounding and in the lever arm of the tangential force: LAMMPS uses the radius,
# lithodem the distance to the middle of the overlap), but they must be statistically alike.
#
# LAMMPS comes from Debian (package lammps, with GRANULAR and Open MPI); it is installed with
# apt-get when `lmp` is missing (as root, or through sudo).
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
bin="$root/build/bench/throughput/throughput"
work=/tmp/lithodem-peers
packing=""
runs=5
steps=2000
warmup=100
threads="1 2"
kn=1000
yield=0
check_every=200
pin=()
width=0.12
density=2700
friction=0.5
gravity=9.81
dt_factor=0.2

usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; exit "${1:-1}"; }
while getopts "b:p:w:r:s:t:k:yc:a:h" opt; do
  case $opt in
    b) bin=$OPTARG ;;
    p) packing=$OPTARG ;;
    w) work=$OPTARG ;;
    r) runs=$OPTARG ;;
    s) steps=$OPTARG ;;
    t) threads=$OPTARG ;;
    k) kn=$OPTARG ;;
    y) yield=1 ;;
    c) check_every=$OPTARG ;;
    a) pin=(taskset -c "$OPTARG") ;;
    h) usage 0 ;;
    *) usage ;;
  esac
done
[[ -x $bin ]] || { echo "lammps_peer.sh: $bin is not an executable (build the throughput target, or pass -b)" >&2; exit 1; }
mkdir -p "$work"
[[ -n $packing ]] || packing="$work/dense_10k_sphere.txt"

# --- LAMMPS -------------------------------------------------------------------------------
if ! command -v lmp >/dev/null 2>&1; then
  echo "lammps_peer.sh: lmp not found, installing the Debian package lammps" >&2
  if [[ $(id -u) -eq 0 ]]; then
    apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y lammps openmpi-bin
  elif command -v sudo >/dev/null 2>&1; then
    sudo apt-get update && sudo DEBIAN_FRONTEND=noninteractive apt-get install -y lammps openmpi-bin
  else
    echo "lammps_peer.sh: cannot install lammps (not root and no sudo)" >&2
    exit 1
  fi
fi
lmp_help=$(lmp -h)
for style in gran/hooke/history wall/gran nve/sphere enforce2d contact/atom erotate/sphere; do
  grep -q "$style" <<<"$lmp_help" || { echo "lammps_peer.sh: this LAMMPS lacks $style (package GRANULAR)" >&2; exit 1; }
done
mpi=(mpirun)
[[ $(id -u) -eq 0 ]] && mpi+=(--allow-run-as-root)
((yield)) && mpi+=(--mca mpi_yield_when_idle 1)

# --- the packing ----------------------------------------------------------------------------
if [[ ! -f $packing ]]; then
  echo "lammps_peer.sh: generating $packing (sphere masses, kn $kn N/m)" >&2
  "$bin" --mass-convention sphere --kn "$kn" --width "$width" --density "$density" \
    --write-packing "$packing" --steps 0 --quiet >&2
fi
data="$work/$(basename "${packing%.*}").data"
rmin=$(awk -v density="$density" -v width="$width" -f "$here/packing_to_lammps.awk" "$packing" 2>&1 >"$data" |
  sed -n 's/^r_min=//p')
[[ -n $rmin ]] || { echo "lammps_peer.sh: converting $packing failed" >&2; exit 1; }
particles=$(grep -c '^[[:space:]]*[0-9]' "$packing")
# The same numbers as lithodem's: dt = factor sqrt(m_min/kn) with the sphere mass of the
# smallest disc, skin = 0.3 r_min (lithodem's default).
read -r dt skin < <(awk -v r="$rmin" -v rho="$density" -v kn="$kn" -v f="$dt_factor" 'BEGIN {
  m = 4.0 / 3.0 * atan2(0, -1) * r * r * r * rho; printf "%.17g %.17g\n", f * sqrt(m / kn), 0.3 * r }')
kt=$(awk -v kn="$kn" 'BEGIN { printf "%.17g", 0.5 * kn }')

lammps() {  # lammps <ranks> <steps> <thermo every> <log>
  local np=$1
  local cmd=(lmp -in "$here/in.dense_discs.lmp" -log "$4" -screen none
    -var data "$data" -var kn "$kn" -var kt "$kt" -var mu "$friction" -var dt "$dt" -var skin "$skin"
    -var width "$width" -var gravity "$gravity" -var warmup "$warmup" -var steps "$2" -var every "$3")
  if ((np == 1)); then ${pin[@]+"${pin[@]}"} "${cmd[@]}"; else ${pin[@]+"${pin[@]}"} "${mpi[@]}" -np "$np" "${cmd[@]}"; fi
}
lithodem() {  # lithodem <threads> <steps> [extra options]
  local nt=$1 s=$2
  shift 2
  if ((yield)); then export OMP_WAIT_POLICY=passive; fi
  ${pin[@]+"${pin[@]}"} "$bin" --packing "$packing" --mass-convention sphere --kn "$kn" --width "$width" --density "$density" \
    --dt-factor "$dt_factor" --warmup "$warmup" --steps "$s" --threads "$nt" "$@"
}

median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }

echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//'), $(nproc) CPUs; load average $(cut -d' ' -f1-3 /proc/loadavg)${pin[@]+; pinned: ${pin[*]}}"
echo "scene: $particles discs from $packing, kn $kn N/m, kt $kt N/m, friction $friction, dt $dt s, skin $skin m, $warmup warm-up + $steps timed steps, $runs runs per code, alternating"
echo "LAMMPS: $(sed -n "s/^Large-scale Atomic\/Molecular Massively Parallel Simulator - //p" <<<"$lmp_help" | head -1) (Debian package $(dpkg-query -W -f "\${Version}" lammps 2>/dev/null || echo "version unknown"))"

tmp=$(mktemp -d "$work/run.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
summary=()
for nt in $threads; do
  for ((k = 1; k <= runs; ++k)); do
    out=$(lithodem "$nt" "$steps")
    line=$(grep '^run 1:' <<<"$out")
    wall=$(sed -E 's/.* steps in ([0-9.]+) s = .*/\1/' <<<"$line")
    cpu=$(sed -E 's/.*process CPU time ([0-9.]+) s.*/\1/' <<<"$line")
    cpp=$(sed -n 's/^particle_steps_per_second=.* contacts_per_particle=//p' <<<"$out")
    echo "$wall $cpu $cpp" >>"$tmp/lithodem.$nt"

    lammps "$nt" "$steps" "$steps" "$tmp/log.lammps"
    # "Loop time of <s> on <P> procs for <N> steps with <M> atoms", then "<pct>% CPU use ...":
    # the last run (the timed one). The CPU percentage is the mean over the ranks.
    lwall=$(grep '^Loop time of' "$tmp/log.lammps" | tail -1 | awk '{ print $4 }')
    lpct=$(grep '% CPU use with' "$tmp/log.lammps" | tail -1 | sed 's/%.*//')
    lcpu=$(awk -v w="$lwall" -v p="$lpct" -v n="$nt" 'BEGIN { printf "%.6g", w * p / 100 * n }')
    # Contacts per particle at the end of the timed run (the last thermo line).
    lcpp=$(awk '/^Step /{ s = 1; next } /^Loop time/{ s = 0 } s && NF == 4 { c = $4 } END { print c }' "$tmp/log.lammps")
    echo "$lwall $lcpu $lcpp" >>"$tmp/lammps.$nt"
    printf "  %d thread(s)/rank(s), run %d: lithodem %.4g s (CPU %.4g s), LAMMPS %.4g s (CPU %.4g s)\n" \
      "$nt" "$k" "$wall" "$cpu" "$lwall" "$lcpu"
  done
  lw=$(awk '{ print $1 }' "$tmp/lithodem.$nt" | median)
  lc=$(awk '{ print $2 }' "$tmp/lithodem.$nt" | median)
  lp=$(awk '{ print $3 }' "$tmp/lithodem.$nt" | median)
  mw=$(awk '{ print $1 }' "$tmp/lammps.$nt" | median)
  mc=$(awk '{ print $2 }' "$tmp/lammps.$nt" | median)
  mp=$(awk '{ print $3 }' "$tmp/lammps.$nt" | median)
  summary+=("$(awk -v nt="$nt" -v n="$particles" -v s="$steps" -v lw="$lw" -v lc="$lc" -v lp="$lp" \
    -v mw="$mw" -v mc="$mc" -v mp="$mp" 'BEGIN {
    printf "%d thread(s) / rank(s): lithodem %.4g particle-steps/s (per CPU second %.4g), LAMMPS %.4g (per CPU second %.4g); ratio %.2fx wall clock, %.2fx per CPU second; contacts per particle: lithodem %.4f (mean over the timed steps), LAMMPS %.4f (last step)",
      nt, n * s / lw, n * s / lc, n * s / mw, n * s / mc, mw / lw, mc / lc, lp, mp }')")
done

if ((check_every > 0)); then
  echo "check: kinetic energy (J) and contacts per particle every $check_every steps, one thread / rank"
  lithodem 1 "$steps" --trace-every "$check_every" | sed -n 's/^trace step=\([0-9]*\) kinetic_energy=\([^ ]*\) contacts_per_particle=\(.*\)$/\1 \2 \3/p' >"$tmp/trace.lithodem"
  lammps 1 "$steps" "$check_every" "$tmp/log.check"
  # The first thermo line of the timed run repeats the last step of the warm-up, computed on
  # atoms LAMMPS has just re-sorted with per-atom values cached from before the sort (its
  # contact count is wrong there): the warm-up's last line is used for that step.
  awk '/^Step /{ s = 1; first = 1; next } /^Loop time/{ s = 0 } s && NF == 4 { if (first && ($1 in seen)) { first = 0; next }; first = 0; seen[$1] = 1; print $1, $3, $4 }' \
    "$tmp/log.check" >"$tmp/trace.lammps"
  printf "  %8s  %14s %14s %8s  %10s %10s\n" step "KE lithodem" "KE LAMMPS" "ratio" "cpp lithodem" "cpp LAMMPS"
  join <(sort -k1,1 "$tmp/trace.lithodem") <(sort -k1,1 "$tmp/trace.lammps") | sort -n |
    awk '{ printf "  %8d  %14.6e %14.6e %8.4f  %12.4f %10.4f\n", $1, $2, $4, $2 / $4, $3, $5;
           kl += $2; km += $4; cl += $3; cm += $5; n++ }
         END { if (n) printf "  %8s  %14.6e %14.6e %8.4f  %12.4f %10.4f\n", "mean", kl / n, km / n, kl / km, cl / n, cm / n }'
fi

echo "load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
for s in "${summary[@]}"; do echo "$s"; done
