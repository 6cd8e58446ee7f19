#!/usr/bin/env bash
# Figures of the firmware core (printed, no pass/fail):
#  - instructions (Ir) per tick of rig_loop_step from callgrind, at the
#    default substeps with every feature of the linear rig on
#    (bench/core/all-features.ini; goal <= 1000 Ir/tick), and with every
#    feature of the hydraulic rig on (bench/core/all-physics.ini: orifice-law
#    valve with lap, chambers, leakage, friction, damper, spring, load cell,
#    at the substeps its oil column needs; goal <= 2500 Ir/tick), and of the
#    default rig (hil/plants/default.ini, 20 substeps at 1 kHz; no goal), and
#    of rig_axes_step on the four-poster (hil/plants/four-poster.ini: four
#    linear platens and the car; no goal);
#  - text/data/bss of the Cortex-M4 soft-float build of the loop's modules
#    (arm-none-eabi-size), and of all of firmware/core.
# Usage: bench/core.sh [BUILD_DIR]   (default build/, made by `make`)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
ticks=20000
[ -x "$build/bench_core" ] || { echo "bench/core.sh: $build/bench_core missing; run make" >&2; exit 1; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
ir_per_tick() { # PLANT GOAL [FUNCTION]
  local fn=${3:-rig_loop_step}
  "$build/bench_core" "$1" 10 >/dev/null
  valgrind --tool=callgrind --callgrind-out-file="$out/cg" --toggle-collect="$fn" \
    "$build/bench_core" "$1" $ticks >"$out/stdout" 2>"$out/log"
  ir=$(callgrind_annotate "$out/cg" 2>/dev/null | awk '/PROGRAM TOTALS/ && !done {gsub(",","",$1); print $1; done=1}')
  local goal=${2:+goal <= $2}
  echo "$fn, $1: $ir Ir over $ticks ticks = $((ir / ticks)) Ir/tick; ${goal:-no goal}"
  echo "  ($(cat "$out/stdout"); x86-64 $(cc --version | head -1),"\
       "$(grep -m1 CMAKE_BUILD_TYPE:STRING "$build/CMakeCache.txt" | cut -d= -f2) build)"
}
ir_per_tick bench/core/all-features.ini 1000
ir_per_tick bench/core/all-physics.ini 2500
ir_per_tick hil/plants/default.ini ""  # the default rig: no goal, a figure
# the four-poster: 4 linear platens and the 7-DOF car with its accelerometers
ir_per_tick hil/plants/four-poster.ini "" rig_axes_step

flags=(-std=c99 -mcpu=cortex-m4 -mthumb -mfloat-abi=soft -Os -ffunction-sections -fdata-sections -DNDEBUG)
loop=(rig_fixed rig_pid rig_valve rig_actuator rig_hydraulic rig_sensor rig_limits
      rig_loop)
for m in "${loop[@]}"; do
  arm-none-eabi-gcc "${flags[@]}" -Ifirmware/core -Ifirmware/generated -c firmware/core/$m.c -o "$out/$m.o"
done
echo "ARM Cortex-M4 -Os soft-float, loop modules (${loop[*]}):"
arm-none-eabi-size -t "$out"/rig_*.o | sed 's|'"$out"'/||'
all=()
for f in firmware/core/*.c; do
  o="$out/all_$(basename "${f%.c}").o"
  arm-none-eabi-gcc "${flags[@]}" -Ifirmware/core -Ifirmware/generated -c "$f" -o "$o"
  all+=("$o")
done
echo "all of firmware/core ($(ls firmware/core/*.c | wc -l) files):"
arm-none-eabi-size -t "${all[@]}" | tail -1
