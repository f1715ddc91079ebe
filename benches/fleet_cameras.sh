#!/usr/bin/env bash
# The camera benchmark of the issue ("cameras at 64x48 RGB + depth at 30 Hz: at least 5 vehicles
# at real time or faster on 2 cores"), as the README reports it: the whole process a user runs,
# `quadsim run fleet_cameras` (five cf2x, each with a 64x48 colour + depth camera at 30 Hz, 20 s
# simulated, the figures and logs included), timed with /usr/bin/time (wall and CPU), RUNS runs
# of each variant with the 1-minute load average before each; medians; real-time factor =
# simulated s / wall s. Variants, from the built-in's text (written into a temporary folder):
#
#   5 cameras          the built-in as shipped
#   5 cameras, no mp4  video = false (the frames are rendered and read back, not encoded)
#   5, no cameras      the same flight without [[sensors.camera]]
#   1 camera           the leader alone (the other vehicles removed)
#   1, no cameras      the leader alone without the camera
#
#   benches/fleet_cameras.sh [QUADSIM_BINARY] [RUNS]
#
# Default binary target/release/quadsim (cargo build --release), 5 runs. The machine may be
# shared: compare figures taken at the same load, and prefer the CPU times when it is high.
set -euo pipefail
cd "$(dirname "$0")/.."
q=$(realpath "${1:-target/release/quadsim}")
runs=${2:-5}
[ -x "$q" ] || {
    echo "no quadsim binary at $q (cargo build --release)" >&2
    exit 2
}
[ -x /usr/bin/time ] || {
    echo "needs /usr/bin/time (apt-get install time)" >&2
    exit 2
}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

src=assets/scenarios/fleet_cameras.toml
airframe=$(realpath urdf/cf2x.urdf)
base=$(sed "s|^airframe = .*|airframe = \"$airframe\"|" "$src")
duration=$(sed -n 's/^duration = \([0-9.]*\)$/\1/p' "$src")
# The camera entry: from [[sensors.camera]] to the blank line after it.
no_camera() { awk '/^\[\[sensors.camera\]\]/{skip=1} skip&&/^$/{skip=0} !skip'; }
# The leader alone: everything before the second [[vehicles]].
leader_only() { awk '/^\[\[vehicles\]\]/{n++} n<2'; }
echo "$base" >"$out/cams5.toml"
echo "$base" | sed 's/^outputs = \(.*\)$/outputs = \1\nvideo = false/' >"$out/cams5_novideo.toml"
echo "$base" | no_camera >"$out/none5.toml"
echo "$base" | leader_only >"$out/cams1.toml"
echo "$base" | leader_only | no_camera >"$out/none1.toml"

echo "machine: $(nproc) cores, $(uname -m), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
echo "binary: $q ($(git rev-parse --short HEAD 2>/dev/null || echo unknown commit)); $runs runs each; $duration s simulated"
printf '%-20s %10s %10s %8s %s\n' variant "wall_s" "cpu_s" "rtf" "load averages before each run"
for v in cams5 cams5_novideo none5 cams1 none1; do
    walls=() cpus=() loads=()
    for ((i = 0; i < runs; i++)); do
        loads+=("$(cut -d' ' -f1 /proc/loadavg)")
        /usr/bin/time -f '%e %U %S' -o "$out/time" "$q" run "$out/$v.toml" --out "$out/run_$v" >/dev/null 2>"$out/stderr" || {
            cat "$out/stderr" >&2
            exit 1
        }
        read -r wall user sys <"$out/time"
        walls+=("$wall")
        cpus+=("$(awk -v u="$user" -v s="$sys" 'BEGIN { printf "%.2f", u + s }')")
    done
    median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
    w=$(median "${walls[@]}")
    c=$(median "${cpus[@]}")
    printf '%-20s %10s %10s %7.2fx %s\n' "$v" "$w" "$c" "$(awk -v d="$duration" -v w="$w" 'BEGIN { print d / w }')" "${loads[*]}"
done
frames=$(find "$out/run_cams5" -name 'camera_front.json' -exec grep -c '"index"' {} + | awk -F: '{ n += $NF } END { print n }')
echo "frames recorded by the 5-camera run: $frames"
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
