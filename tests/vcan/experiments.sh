# experiments.sh - the thesis's experiments on the CAN path inside the VM
# (sourced by in_vm.sh experiments; issue 13 section 1, docs/experiments.md
# "On the CAN path"): modicas-experiments --can vcan0,fd,multi_axis,lockstep
# at 1 kHz, each run with its own pa10-sim --backend mujoco --lockstep
# --fd --multi-axis (started by the program, host_tools/experiments/
# can_plant.hpp), the hand sent to pa10-sim's --control socket every cycle.
# Files in the VM's /tmp (the control socket cannot live on the 9p share),
# copied to OUT/canfd/ at the end: results.json ("at_1khz_canfd"),
# runs.json, runs/1000/*.csv, pa10-sim.log.
#
# EXP_CANFD_ONLY: the runs (modicas-experiments --only, comma-separated);
# default the subset that fits a TCG VM (docs/experiments.md says which).

EXP_DIR=/tmp/exp-canfd
rm -rf "$EXP_DIR"
mkdir -p "$EXP_DIR"
exp_only=${EXP_CANFD_ONLY:-t51}
echo "experiments.sh: modicas-experiments --can vcan0,fd,multi_axis,lockstep --rates 1000 --only $exp_only"
t0=$(date +%s)
timeout "${EXP_CANFD_TIMEOUT:-2400}" "$build/bin/modicas-experiments" --can vcan0,fd,multi_axis,lockstep \
  --rates 1000 --only "$exp_only" --can-attempts "${EXP_CANFD_ATTEMPTS:-3}" --out "$EXP_DIR"
exp_rc=$?
echo "experiments.sh: exit $exp_rc after $(( $(date +%s) - t0 )) s in the VM"
mkdir -p "$out/canfd"
cp -r "$EXP_DIR"/. "$out/canfd/"
if [ "$exp_rc" -eq 0 ] && [ -s "$out/canfd/results.json" ]; then
  echo "PASS $(grep -c '"name"' "$out/canfd/runs.json")" > "$out/status"
else
  echo "FAIL modicas-experiments exit $exp_rc" > "$out/status"
  exit 1
fi
