#!/usr/bin/env bash
# layering.sh - a wrong-way include is a build error (docs/architecture.md,
# "Dependencies"). Each probe is one #include compiled (-fsyntax-only) with
# the include path of a folder, as the Makefile gives it (INC_* from
# mk/hal.mk); the wrong ones must fail, the right ones must compile (so the
# check itself can fail both ways). Then no source in firmware/, hal/ or
# sim_hal/ may reach around its path with a relative include ("../").
#
# Usage: CC=... CFLAGS=... INC_FIRMWARE=... INC_HAL=... INC_SIM=... INC_PA10SIM=...
#        bash tests/hal/layering.sh OUTDIR
# Exit 0 if every probe behaves, 1 otherwise (each failure named).
set -u
OUT=${1:?usage: layering.sh OUTDIR}
mkdir -p "$OUT"
: "${CC:?}" "${INC_FIRMWARE:?}" "${INC_HAL:?}" "${INC_SIM:?}" "${INC_PA10SIM:?}"
CFLAGS=${CFLAGS:-}
pass=0
fail=0

# probe FOLDER-NAME INCLUDE-FLAGS HEADER ok|error
probe() {
  local who=$1 inc=$2 hdr=$3 want=$4 f
  f="$OUT/probe_$(echo "$who-$hdr" | tr '/.' '__').c"
  printf '#include "%s"\nint layering_probe;\n' "$hdr" >"$f"
  # shellcheck disable=SC2086
  if $CC $inc $CFLAGS -fsyntax-only "$f" 2>"$f.err"; then got=ok; else got=error; fi
  if [ "$got" = "$want" ]; then
    pass=$((pass + 1))
  else
    fail=$((fail + 1))
    echo "FAIL: $who including \"$hdr\": expected $want, got $got"
    [ "$got" = error ] && sed 's/^/    /' "$f.err"
  fi
}

# the firmware: its own folders, the HAL interface, proto -- not the drivers, not the plant
probe firmware "$INC_FIRMWARE" core/runtime.h ok
probe firmware "$INC_FIRMWARE" hal.h ok
probe firmware "$INC_FIRMWARE" hal_registry.h ok
probe firmware "$INC_FIRMWARE" flagnames.h ok
probe firmware "$INC_FIRMWARE" mujoco_plant.h error
probe firmware "$INC_FIRMWARE" render_egl.h error
probe firmware "$INC_FIRMWARE" pa10_can.h error
probe firmware "$INC_FIRMWARE" can_io.h error
probe firmware "$INC_FIRMWARE" pa10-sim/bus_sim.h error
probe firmware "$INC_FIRMWARE" sim_hal/mujoco_plant.h error
probe firmware "$INC_FIRMWARE" hal/pa10_can.h error
# the drivers: the HAL, proto, the pure math -- not the firmware's modules, not the plant
probe hal "$INC_HAL" hal.h ok
probe hal "$INC_HAL" can_io.h ok
probe hal "$INC_HAL" can_profile.h ok
probe hal "$INC_HAL" pa10_kin.h ok
probe hal "$INC_HAL" core/runtime.h error
probe hal "$INC_HAL" runtime.h error
probe hal "$INC_HAL" control/tcl_rob.h error
probe hal "$INC_HAL" comm/cpm.h error
probe hal "$INC_HAL" mujoco_plant.h error
probe hal "$INC_HAL" bus_sim.h error
# the plant: the HAL interface, proto, itself -- not the firmware, not the CAN drivers
probe sim_hal "$INC_SIM" hal.h ok
probe sim_hal "$INC_SIM" hal_path.h ok
probe sim_hal "$INC_SIM" mujoco_plant.h ok
probe sim_hal "$INC_SIM" core/runtime.h error
probe sim_hal "$INC_SIM" kin/pa10_kin.h error
probe sim_hal "$INC_SIM" pa10_can.h error
probe sim_hal "$INC_SIM" can_io.h error
# pa10-sim: the HAL interface, the CAN parts it shares with the master, proto
probe pa10-sim "$INC_PA10SIM" can_io.h ok
probe pa10-sim "$INC_PA10SIM" can_pdo.h ok
probe pa10-sim "$INC_PA10SIM" bus_sim.h ok
probe pa10-sim "$INC_PA10SIM" mujoco_plant.h error
probe pa10-sim "$INC_PA10SIM" core/runtime.h error

# no relative include reaching out of a folder
rel=$(grep -rnE '^[[:space:]]*#[[:space:]]*include[[:space:]]*"\.\./' firmware hal sim_hal 2>/dev/null)
if [ -n "$rel" ]; then
  fail=$((fail + 1))
  echo "FAIL: relative includes out of a folder:"
  echo "$rel" | sed 's/^/    /'
else
  pass=$((pass + 1))
fi

echo "layering: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
