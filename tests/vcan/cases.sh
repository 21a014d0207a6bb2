# cases.sh - the vcan test cases (sourced inside the VM by in_vm.sh).
# Control rate 250 Hz (4 ms) in lockstep, 100 Hz for the one --clock
# realtime case: the VM runs under TCG, many times slower than the
# machine (docs/can-profile.md, "Tests").
#
# vcase NAME 'PA10-SIM ARGS' 'MODICASD ARGS' SCENARIO 'CHECK ARGS'
# Fault cases run paced to real time (--pace 1) where heartbeats or the
# consumer timeout matter, because those run on the wall clock; the
# detection limits are the documented ones (docs/can-profile.md, "Faults").
# A silent drive sends neither TPDOs nor heartbeats: in lockstep each
# missing answer is waited for up to 250 ms, so the heartbeat timeout may
# come first; either cause is right (the in-process test checks the TPDO
# one exactly).

HOME_Q=0,30,90,0,60,0
LONG_Q=20,20,80,20,50,20

# ---- motion, the bus per cycle, the end ------------------------------------------
# two lost TPDOs of W3 are tolerated: no fault, two gaps in the capture
vcase ptp_lockstep "--lockstep --inject 'at 0.3 drop-tpdo W3 2'" "" ptp.scn \
  "--exit 0 --no-fault --final-q $HOME_Q --tol 0.01 --cycles --missing-tpdo 6:2 --after-exit"
vcase lin_lockstep "--lockstep" "" lin.scn \
  "--exit 0 --no-fault --final-tcp 20,640,300 --tol-mm 0.5 --cycles --after-exit"
vcase ptp_fd "--lockstep --fd" "--can vcan0,fd,lockstep" ptp.scn \
  "--exit 0 --no-fault --final-q $HOME_Q --tol 0.01 --cycles --fd --after-exit"
vcase ptp_mujoco "--lockstep --backend mujoco" "" ptp.scn \
  "--exit 0 --no-fault --final-q $HOME_Q --tol 0.1 --cycles --after-exit"
# commands over DDS from the host tool, the arm over CAN
vcase_host dds_ptp "--lockstep" "--pace 1 --domain 17 --host-lease 5 --max-time 60" host_ptp.txt \
  "--exit 0 --no-fault --final-q $HOME_Q --tol 0.01 --cycles --after-exit"
vcase ptp_realtime "--priority 70" "--can vcan0 --clock realtime --rate 100" ptp_rt.scn \
  "--period 0.01 --exit 0 --no-fault --final-q $HOME_Q --tol 0.06 --sync-period 0.01 --after-exit"

# ---- faults: detected in time, the documented reaction, reported, RESET --------------
vcase fault_emcy "--lockstep --inject 'at 0.3 emcy S2 0x2310'" "" recover.scn \
  "--exit 0 --fault DRIVE --inject-t 0.3 --within 0.004 --reaction brakes --reset-ok-at 0.7 \
   --final-q $HOME_Q --tol 0.01 --log 'drive S2 \\(node 2\\): EMCY 0x2310 continuous over-current'"
vcase fault_silent "--lockstep --inject 'at 0.3 silent E1 0.5'" "--pace 1" recover_late.scn \
  "--exit 0 --fault DRIVE --inject-t 0.3 --within 0.012 --reaction brakes --reset-fails-at 0.75 \
   --reset-ok-at 1.0 --final-q $HOME_Q --tol 0.01 --missing-tpdo 3:125 --cycles \
   --log 'drive E1 \\(node 3\\): (no TPDO for 3 cycles|heartbeat lost)'"
vcase fault_heartbeat "--lockstep --inject 'at 0.3 heartbeat-stop W2 0.5'" "--pace 1" recover_late.scn \
  "--exit 0 --fault DRIVE --inject-t 0.3 --within 0.30 --reaction brakes --reset-fails-at 0.75 \
   --reset-ok-at 1.0 --final-q $HOME_Q --tol 0.01 --log 'drive W2 \\(node 5\\): heartbeat lost'"
vcase fault_drop_rpdo "--lockstep --inject 'at 0.3 drop-rpdo W1 3'" "" recover.scn \
  "--exit 0 --fault DRIVE_WATCHDOG --inject-t 0.3 --within 0.016 --reaction brakes --reset-ok-at 0.7 \
   --final-q $HOME_Q --tol 0.01 --log 'drive W1 \\(node 4\\): EMCY 0x8250 RPDO timeout' \
   --sim-log 'W1 EMCY 0x8250'"
vcase fault_drop_tpdo3 "--lockstep --inject 'at 0.3 drop-tpdo W3 3'" "" recover.scn \
  "--exit 0 --fault DRIVE --inject-t 0.3 --within 0.012 --reaction brakes --reset-ok-at 0.7 \
   --final-q $HOME_Q --tol 0.01 --log 'drive W3 \\(node 6\\): no TPDO for 3 cycles'"
vcase fault_delay_tpdo "--lockstep --inject 'at 0.3 delay-tpdo S1 2 0.2'" "" recover.scn \
  "--exit 0 --fault DRIVE --inject-t 0.3 --within 0.012 --reaction brakes --reset-ok-at 0.7 \
   --final-q $HOME_Q --tol 0.01 --log 'drive S1 \\(node 1\\): TPDO stale'"
vcase fault_busoff "--lockstep --inject 'at 0.3 bus-off 2.0'" "" long.scn \
  "--exit 1 --fault HAL_READ --inject-t 0.3 --within 0.004 --reaction brakes \
   --fatal-within 0.044 --log 'bus: bus-off'"
vcase fault_passive "--lockstep --inject 'at 0.3 error-passive 0.6'" "" recover_late.scn \
  "--exit 0 --fault HAL_WRITE --inject-t 0.3 --within 0.004 --reaction ramp --reset-fails-at 0.75 \
   --reset-ok-at 1.0 --final-q $HOME_Q --tol 0.01 --log 'bus: error-passive'"
vcase fault_fts_silent "--lockstep --inject 'at 0.3 silent fts 0.2'" "--pace 1" recover.scn \
  "--exit 0 --fault FTS --inject-t 0.3 --within 0.012 --reaction ramp --reset-ok-at 0.7 \
   --final-q $HOME_Q --tol 0.01"
vcase fault_identity "--lockstep --inject 'identity W3'" "" ptp.scn \
  "--exit 3 --log 'drive W3 \\(node 6\\): wrong identity: product code: 0x1018:02 is 0x000a1007, expected 0x000a1006'"

# ---- the packaged modicasd (make deb; tests/deb/pkg_modicasd.sh) -----------------------
# The modicas package alone, installed into build/deb/root (make deb-root), runs
# --hal pa10_can; once modicasd is built without MuJoCo (the module
# build/lib/modicas/hal_mujoco.so exists) every libmujoco is an empty file for the
# run (a mount namespace of its own) and its /proc/PID/maps is checked.
PKG_HIDE=0
[ -f "$build/lib/modicas/hal_mujoco.so" ] && PKG_HIDE=1
VCAN_MODICASD="bash tests/deb/pkg_modicasd.sh $build/deb/root $PKG_HIDE /tmp/vcan/pkg_ptp" \
vcase pkg_ptp "--lockstep" "" ptp.scn \
  "--exit 0 --no-fault --final-q $HOME_Q --tol 0.01 --cycles --after-exit \
   --log 'pkg_modicasd: (modicasd.s maps: no MuJoCo|pre-module build)'"
