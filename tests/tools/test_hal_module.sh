#!/usr/bin/env bash
# test_hal_module.sh - the plant as a loadable module (docs/architecture.md,
# "The HAL registry and the plant module"): modicasd and pa10-sim link no
# MuJoCo, EGL, OpenGL or PNG; hal_mujoco.so does and exports one symbol; the
# module and the models are found beside the executable (an installed-like
# tree in a temporary directory) or by $MODICAS_HAL_DIR / $MODICAS_MODEL_DIR
# / [hal] model; a missing or broken module exits 5 naming the package
# modicas-sim; no source-tree path is in the shipped binaries' data.
# Usage: bash tests/tools/test_hal_module.sh BUILD_DIR   (run from the repository root)
set -u
B=${1:?usage: test_hal_module.sh BUILD_DIR}
BIN=$B/bin
MOD=$B/lib/modicas/hal_mujoco.so
MODELS=$B/share/modicas/models
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
pass=0
fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }
GRAPHICS='mujoco|libEGL|libOpenGL|libGL[.X]|libGLX|libpng'

# 1. what each file links: the direct NEEDED entries, and ldd's whole closure
for p in "$BIN/modicasd" "$BIN/pa10-sim"; do
  needed=$(readelf -d "$p" | grep NEEDED)
  [ -n "$needed" ] && ! grep -Eq "$GRAPHICS" <<<"$needed" && ok || bad "$p NEEDED: $needed"
  closure=$(ldd "$p")
  ! grep -Eq "$GRAPHICS" <<<"$closure" && ok || bad "$p loads (ldd): $(grep -E "$GRAPHICS" <<<"$closure")"
done
# the same check finds them where they are (it can fail)
needed=$(readelf -d "$MOD" | grep NEEDED)
grep -q 'libmujoco' <<<"$needed" && grep -q 'libEGL' <<<"$needed" && grep -q 'libpng' <<<"$needed" \
  && ok || bad "hal_mujoco.so NEEDED: $needed"
exports=$(nm -D --defined-only "$MOD" | awk '{print $3}' | sort | tr '\n' ' ')
[ "$exports" = "modicas_hal_module " ] && ok || bad "hal_mujoco.so exports: $exports"

# 2. no path of the source tree in the data of the shipped files (the debug
# info may name it; .rodata must not). The unit tests keep MODICAS_SOURCE_DIR:
# the check finds it there.
src=$(pwd)
for f in "$BIN/modicasd" "$BIN/pa10-sim" "$MOD"; do
  ! readelf -p .rodata "$f" 2>/dev/null | grep -qF "$src" && ok || bad "$f has $src in .rodata"
done
readelf -p .rodata "$BIN/unit_tests" 2>/dev/null | grep -qF "$src" && ok || bad "control: unit_tests' .rodata lacks $src"

# 3. --help: linked instances and the modules
out=$("$BIN/modicasd" --help)
grep -q "linked in: ideal, ndi, pa10_can;" <<<"$out" && ok || bad "--help: linked instances: $out"
grep -q "mujoco (package modicas-sim)" <<<"$out" && ok || bad "--help: module list"
grep -q "^5 the HAL is a module" <<<"$out" && ok || bad "--help: exit code 5"

# 4. a scenario on the plant, in an installed-like tree: usr/bin, usr/lib/modicas, usr/share/modicas/models
cat >"$TMP/run.scn" <<'SCN'
@0 INIT
@1 START
@2 UNLOCK
@5 PTP 5 30 80 0 60 0 wait
done+0.05 EXIT
SCN
R=$TMP/root/usr
mkdir -p "$R/bin" "$R/lib/modicas" "$R/share/modicas/models"
cp "$BIN/modicasd" "$R/bin/"
cp "$MOD" "$R/lib/modicas/"
cp "$MODELS"/*.xml "$R/share/modicas/models/"
run() { env -u MODICAS_HAL_DIR -u MODICAS_MODEL_DIR "$@"; }
run "$BIN/modicasd" --hal mujoco --scenario "$TMP/run.scn" --telemetry-out "$TMP/build.csv" 2>"$TMP/e"
rc=$?; [ $rc -eq 0 ] && ok || bad "build tree: exit $rc: $(cat "$TMP/e")"
run "$R/bin/modicasd" --hal mujoco --scenario "$TMP/run.scn" --telemetry-out "$TMP/inst.csv" 2>"$TMP/e"
rc=$?; [ $rc -eq 0 ] && ok || bad "installed tree: exit $rc: $(cat "$TMP/e")"
cmp -s "$TMP/build.csv" "$TMP/inst.csv" && [ -s "$TMP/inst.csv" ] && ok || bad "installed tree: other telemetry"
# through a symbolic link to the executable: still its own directory
ln -s "$R/bin/modicasd" "$TMP/modicasd-link"
run "$TMP/modicasd-link" --hal mujoco --scenario "$TMP/run.scn" --telemetry-out "$TMP/link.csv" 2>"$TMP/e"
rc=$?; [ $rc -eq 0 ] && cmp -s "$TMP/build.csv" "$TMP/link.csv" && ok || bad "via a symlink: exit $rc: $(cat "$TMP/e")"

# 5. no module: exit 5, the package named; a broken module: exit 5, dlopen's reason
mkdir -p "$TMP/empty"
MODICAS_HAL_DIR=$TMP/empty "$BIN/modicasd" --hal mujoco --max-time 0.01 2>"$TMP/e"; rc=$?
[ $rc -eq 5 ] && grep -q "modicas-sim" "$TMP/e" && grep -qF "$TMP/empty/hal_mujoco.so" "$TMP/e" \
  && ok || bad "no module: exit $rc: $(cat "$TMP/e")"
mv "$R/lib/modicas/hal_mujoco.so" "$TMP/hal_mujoco.so.away"
run "$R/bin/modicasd" --hal mujoco --max-time 0.01 2>"$TMP/e"; rc=$?
[ $rc -eq 5 ] && grep -qF "$R/lib/modicas/hal_mujoco.so" "$TMP/e" && grep -q "apt install modicas-sim" "$TMP/e" \
  && ok || bad "installed tree without the module: exit $rc: $(cat "$TMP/e")"
# ... while the linked instances work without it
run "$R/bin/modicasd" --hal ideal --scenario "$TMP/run.scn" 2>"$TMP/e"; rc=$?
[ $rc -eq 0 ] && ok || bad "ideal without the module: exit $rc: $(cat "$TMP/e")"
mv "$TMP/hal_mujoco.so.away" "$R/lib/modicas/hal_mujoco.so"
mkdir -p "$TMP/broken"
echo "not an ELF file" >"$TMP/broken/hal_mujoco.so"
MODICAS_HAL_DIR=$TMP/broken "$BIN/modicasd" --hal mujoco --max-time 0.01 2>"$TMP/e"; rc=$?
[ $rc -eq 5 ] && grep -q "modicas-sim" "$TMP/e" && grep -qi "elf\|header\|short" "$TMP/e" \
  && ok || bad "broken module: exit $rc: $(cat "$TMP/e")"
# an unknown name stays a usage error (2) that lists the known ones
"$BIN/modicasd" --hal nosuch --max-time 0.01 2>"$TMP/e"; rc=$?
[ $rc -eq 2 ] && grep -q "known: .*ideal" "$TMP/e" && ok || bad "unknown hal: exit $rc: $(cat "$TMP/e")"

# 6. models: none beside the executable -> exit 3 naming the path tried;
# $MODICAS_MODEL_DIR and [hal] model each find it
mv "$R/share/modicas/models" "$TMP/models.away"
run "$R/bin/modicasd" --hal mujoco --max-time 0.01 2>"$TMP/e"; rc=$?
[ $rc -eq 3 ] && grep -qF "$R/share/modicas/models/pa10_6c.xml" "$TMP/e" && grep -q "MODICAS_MODEL_DIR" "$TMP/e" \
  && ok || bad "no models: exit $rc: $(cat "$TMP/e")"
MODICAS_MODEL_DIR=$TMP/models.away "$R/bin/modicasd" --hal mujoco --scenario "$TMP/run.scn" \
  --telemetry-out "$TMP/env.csv" 2>"$TMP/e"; rc=$?
[ $rc -eq 0 ] && cmp -s "$TMP/build.csv" "$TMP/env.csv" && ok || bad "MODICAS_MODEL_DIR: exit $rc: $(cat "$TMP/e")"
printf '[hal]\nmodel = %s\n' "$TMP/models.away/pa10_6c.xml" >"$TMP/model.ini"
run "$R/bin/modicasd" --config "$TMP/model.ini" --hal mujoco --scenario "$TMP/run.scn" \
  --telemetry-out "$TMP/ini.csv" 2>"$TMP/e"; rc=$?
[ $rc -eq 0 ] && cmp -s "$TMP/build.csv" "$TMP/ini.csv" && ok || bad "[hal] model: exit $rc: $(cat "$TMP/e")"

# 7. pa10-sim's plant backend is the same module (it fails before any CAN when the module is missing)
MODICAS_HAL_DIR=$TMP/empty "$BIN/pa10-sim" --can modicas-nosuch0 --backend mujoco 2>"$TMP/e"; rc=$?
[ $rc -ne 0 ] && grep -q "modicas-sim" "$TMP/e" && ok || bad "pa10-sim without the module: exit $rc: $(cat "$TMP/e")"
run "$BIN/pa10-sim" --can modicas-nosuch0 --backend mujoco 2>"$TMP/e"; rc=$?
[ $rc -ne 0 ] && ! grep -q "modicas-sim" "$TMP/e" && grep -qi "modicas-nosuch0" "$TMP/e" \
  && ok || bad "pa10-sim with the module (the plant opens, the CAN interface does not): exit $rc: $(cat "$TMP/e")"

echo "test_hal_module: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
