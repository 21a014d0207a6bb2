#!/usr/bin/env bash
#
# test_modicas_kin.sh - black-box tests of the modicas-kin command-line tool.
#
#   bash tests/tools/test_modicas_kin.sh build/bin/modicas-kin
#
# What is checked, and against what:
#   - fk at the reference poses of /work/shared/reference/pa10-6c.md (position,
#     rotation, det J, singularity flags), the tool transform against R t and
#     R Rz Ry Rx computed here from the flange pose;
#   - ikvel (dls and adjoint) by central finite differences of the tool's own
#     fk along the returned joint rates: the TCP twist they produce must be the
#     commanded one (or, where the method may restrict or must self-move, the
#     documented substitute);
#   - the command-line contract: every bad input exits 2 with exactly one line
#     on stderr and nothing on stdout; --help exits 0.
# python3 with the json module only does the arithmetic (no numpy).
#
# Prints one line per failure and, last, "modicas-kin tests: N passed, M failed";
# exits 1 if any failed, 2 on a usage error of this script.

set -u

if [[ $# -ne 1 ]]; then
    echo "usage: $0 path/to/modicas-kin" >&2
    exit 2
fi
BIN=$1
if [[ ! -x $BIN ]]; then
    echo "$0: not an executable: $BIN" >&2
    exit 2
fi
case $BIN in /*) ;; *) BIN=$PWD/$BIN ;; esac
export MODICAS_KIN=$BIN

T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT

passed=0
failed=0
good() { passed=$((passed + 1)); }
bad() {
    failed=$((failed + 1))
    echo "FAIL: $1: $2"
}

# ---- the python side: helpers for the checks ---------------------------------
# check.py OUT_JSON CODE ARGS...: loads the tool's output into d, makes the
# tool's positional numbers available as Q (joints, deg), X (twist, mm/s and
# deg/s) and TCP (--tcp values or None), then runs CODE (assert statements).
cat >"$T/check.py" <<'PY'
import json, math, os, subprocess, sys

BIN = os.environ["MODICAS_KIN"]
D2R = math.pi / 180.0
R2D = 180.0 / math.pi

def tool(*args):
    r = subprocess.run([BIN] + [str(a) for a in args], capture_output=True, text=True)
    if r.returncode != 0:
        raise AssertionError("%s: exit %d: %s" % (" ".join(map(str, args)), r.returncode, r.stderr.strip()))
    return json.loads(r.stdout)

def num(x):
    return repr(float(x))   # full precision; never "-.5"

def fk(q, tcp=None):
    args = ["fk"] + [num(v) for v in q]
    if tcp:
        args += ["--tcp"] + [num(v) for v in tcp]
    return tool(*args)

def near(a, b, tol, what="value"):
    assert abs(a - b) <= tol, "%s: got %r, want %r (tol %g)" % (what, a, b, tol)

def rnear(a, b, rtol, what="value"):
    assert abs(a - b) <= rtol * abs(b), "%s: got %r, want %r (rel tol %g)" % (what, a, b, rtol)

def vnear(a, b, tol, what="vector"):
    assert len(a) == len(b), "%s: length %d, want %d" % (what, len(a), len(b))
    for i, (x, y) in enumerate(zip(a, b)):
        near(x, y, tol, "%s[%d]" % (what, i))

def mnear(A, B, tol, what="matrix"):
    for i in range(3):
        vnear(A[i], B[i], tol, "%s[%d]" % (what, i))

def norm(v):
    return math.sqrt(sum(x * x for x in v))

def matmul(A, B):
    return [[sum(A[i][k] * B[k][j] for k in range(3)) for j in range(3)] for i in range(3)]

def matvec(A, v):
    return [sum(A[i][k] * v[k] for k in range(3)) for i in range(3)]

def transpose(A):
    return [[A[j][i] for j in range(3)] for i in range(3)]

def rpy_to_R(roll, pitch, yaw):   # degrees; R = Rz(yaw) Ry(pitch) Rx(roll)
    cr, sr = math.cos(roll * D2R), math.sin(roll * D2R)
    cp, sp = math.cos(pitch * D2R), math.sin(pitch * D2R)
    cy, sy = math.cos(yaw * D2R), math.sin(yaw * D2R)
    Rx = [[1, 0, 0], [0, cr, -sr], [0, sr, cr]]
    Ry = [[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]]
    Rz = [[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]]
    return matmul(Rz, matmul(Ry, Rx))

def quat_to_R(q):
    w, x, y, z = q
    return [[w*w + x*x - y*y - z*z, 2*(x*y - w*z), 2*(x*z + w*y)],
            [2*(x*y + w*z), w*w - x*x + y*y - z*z, 2*(y*z - w*x)],
            [2*(x*z - w*y), 2*(y*z + w*x), w*w - x*x - y*y + z*z]]

def fd_twist(q, qdot, tcp=None, h=1e-3):
    """TCP twist [mm/s, deg/s] produced by joint rates qdot [deg/s] at q [deg],
    by central differences of fk over +-h seconds."""
    qp = [a + h * b for a, b in zip(q, qdot)]
    qm = [a - h * b for a, b in zip(q, qdot)]
    fp, fm = fk(qp, tcp), fk(qm, tcp)
    v = [(a - b) / (2 * h) for a, b in zip(fp["p_mm"], fm["p_mm"])]
    dR = matmul(fp["R"], transpose(fm["R"]))        # = exp(S(w) 2h)
    sw = [(dR[2][1] - dR[1][2]) / 2, (dR[0][2] - dR[2][0]) / 2, (dR[1][0] - dR[0][1]) / 2]
    s = norm(sw)
    ang = math.asin(min(1.0, s))
    k = ang / s if s > 0 else 1.0
    w = [c * k / (2 * h) * R2D for c in sw]
    return v + w

def twist_ok(got, want, rtol=1e-5, what="twist"):
    scale = max(norm(want), 1.0)
    for i in range(6):
        near(got[i], want[i], rtol * scale, "%s[%d] (mm/s, deg/s)" % (what, i))

def parallel_scale(got, want):
    """k with got = k want; asserts that got is parallel to want."""
    k = sum(a * b for a, b in zip(got, want)) / sum(b * b for b in want)
    resid = [a - k * b for a, b in zip(got, want)]
    assert norm(resid) <= 1e-5 * max(norm(want), 1.0), \
        "twist not parallel to the command: got %r, want k * %r" % (got, want)
    return k

# --- the tool's arguments: positional numbers and --tcp ---
ARITY = {"--method": 1, "--tcp": 6, "--lambda0": 1, "--wt": 1, "--qdot-max": 1, "--v-max": 1}
args = sys.argv[3:]
pos, TCP, OPT = [], None, {}
i = 1   # args[0] is the subcommand
while i < len(args):
    a = args[i]
    if a in ARITY:
        vals = args[i + 1:i + 1 + ARITY[a]]
        OPT[a] = vals
        if a == "--tcp":
            TCP = [float(v) for v in vals]
        i += 1 + ARITY[a]
    elif a == "--" or (a.startswith("--") and "=" in a):
        i += 1
    else:
        pos.append(float(a))
        i += 1
Q, X = pos[:6], pos[6:12]

try:
    with open(sys.argv[1]) as f:
        text = f.read()
    assert text.count("\n") == 1, "output is not exactly one line"
    d = json.loads(text)
    assert isinstance(d, dict), "output is not a JSON object"
    exec(sys.argv[2])
except AssertionError as e:
    print(e)
    sys.exit(1)
except Exception as e:
    print("%s: %s" % (type(e).__name__, e))
    sys.exit(1)
PY

# ---- the bash side -----------------------------------------------------------

# check NAME CODE ARGS...: the tool must exit 0 with an empty stderr and one
# JSON object on stdout, for which the python CODE must pass.
check() {
    local name=$1 code=$2
    shift 2
    local rc=0 msg
    "$BIN" "$@" >"$T/out" 2>"$T/err" || rc=$?
    if [[ $rc -ne 0 ]]; then
        bad "$name" "exit $rc: $(head -c 300 "$T/err")"
        return
    fi
    if [[ -s $T/err ]]; then
        bad "$name" "stderr not empty: $(head -c 300 "$T/err")"
        return
    fi
    if msg=$(python3 "$T/check.py" "$T/out" "$code" "$@" 2>&1); then
        good
    else
        bad "$name" "$msg"
    fi
}

# fails WANT_RC NAME ARGS...: the tool must exit WANT_RC, print nothing on
# stdout and exactly one non-empty line on stderr.
fails() {
    local want=$1 name=$2
    shift 2
    local rc=0
    "$BIN" "$@" >"$T/out" 2>"$T/err" </dev/null || rc=$?
    local lines
    lines=$(wc -l <"$T/err")
    if [[ $rc -ne $want ]]; then
        bad "$name" "exit $rc, want $want (stderr: $(head -c 200 "$T/err"))"
    elif [[ -s $T/out ]]; then
        bad "$name" "stdout not empty: $(head -c 200 "$T/out")"
    elif [[ $lines -ne 1 || $(head -c 1 "$T/err" | wc -c) -eq 0 ]]; then
        bad "$name" "stderr has $lines lines, want one: $(head -c 300 "$T/err")"
    elif [[ $(tr -d '\n' <"$T/err") != modicas-kin:* ]]; then
        bad "$name" "stderr does not name the tool: $(cat "$T/err")"
    else
        good
    fi
}
usage_error() { fails 2 "$@"; }

# helps NAME ARGS...: exit 0, usage text on stdout naming the exit codes.
helps() {
    local name=$1
    shift
    local rc=0
    "$BIN" "$@" >"$T/out" 2>"$T/err" || rc=$?
    if [[ $rc -ne 0 ]]; then
        bad "$name" "exit $rc"
    elif [[ -s $T/err ]]; then
        bad "$name" "stderr not empty: $(head -c 200 "$T/err")"
    elif ! grep -q "Usage:" "$T/out" || ! grep -q "Exit codes" "$T/out"; then
        bad "$name" "help text lacks Usage: or Exit codes"
    else
        good
    fi
}

# ---- fk: the reference poses of pa10-6c.md -------------------------------------
# p_EE [mm] to 1e-3, R to 1e-9, det J [m^3] (the table gives mm^3) to 1e-6 relative.

check "fk home pose" '
vnear(d["p_mm"], [0, 0, 1317], 1e-3, "p_mm")
mnear(d["R"], [[1,0,0],[0,1,0],[0,0,1]], 1e-9, "R")
near(d["detJ"], 0.0, 1e-15, "detJ")
assert d["singular"] == {"arm": True, "wrist": True, "shoulder": True}, d["singular"]
' fk 0 0 0 0 0 0

check "fk working pose 0,15,100,0,-25,0" '
vnear(d["p_mm"], [0, 621.496, 548.810], 1e-3, "p_mm")
mnear(d["R"], [[1,0,0],[0,0,1],[0,-1,0]], 1e-9, "R")
rnear(d["detJ"], 4.957881e-2, 1e-6, "detJ")
rnear(d["manipulability"], 4.957881e-2, 1e-6, "manipulability")
assert d["singular"] == {"arm": False, "wrist": False, "shoulder": False}, d["singular"]
' fk 0 15 100 0 -25 0

check "fk wrist-singular pose 0,10,80,0,0,0" '
vnear(d["p_mm"], [0, 628.142, 760.163], 1e-3, "p_mm")
mnear(d["R"], [[1,0,0],[0,0,1],[0,-1,0]], 1e-9, "R")
near(d["detJ"], 0.0, 1e-15, "detJ")
assert d["singular"] == {"arm": False, "wrist": True, "shoulder": False}, d["singular"]
near(d["distance"]["wrist_deg"], 0.0, 1e-9, "distance.wrist_deg")
' fk 0 10 80 0 0 0

check "fk near-singular pose 0,11,81,0,-2,0" '
vnear(d["p_mm"], [0, 635.572, 741.980], 1e-3, "p_mm")
mnear(d["R"], [[1,0,0],[0,0,1],[0,-1,0]], 1e-9, "R")
rnear(d["detJ"], 4.210954e-3, 1e-6, "detJ")
assert not any(d["singular"].values()), d["singular"]
near(d["distance"]["wrist_deg"], 2.0, 1e-9, "distance.wrist_deg")
' fk 0 11 81 0 -2 0

check "fk pose 0,30,90,0,60,0 (negative det)" '
vnear(d["p_mm"], [0, 640.692, 396.711], 1e-3, "p_mm")
mnear(d["R"], [[1,0,0],[0,-1,0],[0,0,-1]], 1e-9, "R")
rnear(d["detJ"], -1.198488e-1, 1e-6, "detJ")
rnear(d["manipulability"], 1.198488e-1, 1e-6, "manipulability")
' fk 0 30 90 0 60 0

check "fk experiment target (-90,14.986,100.124,0,-25.110,0)" '
vnear(d["p_mm"], [621, 0, 548], 0.5, "p_mm")
vnear(d["rpy_deg"], [-90, 0, -90], 0.05, "rpy_deg")
' fk -90 14.986 100.124 0 -25.110 0

check "fk distances at the working pose" '
l2, l3 = 450.0, 480.0
dh = l2 * math.sin(15 * D2R) + l3 * math.sin(115 * D2R)
near(d["distance"]["shoulder_mm"], dh, 1e-9, "distance.shoulder_mm")
near(d["distance"]["arm_deg"], 80.0, 1e-9, "distance.arm_deg")
near(d["distance"]["wrist_deg"], 25.0, 1e-9, "distance.wrist_deg")
' fk 0 15 100 0 -25 0

# A shoulder singularity alone: wrist centre on the S1 axis, dh = 0, with the
# elbow bent and the wrist regular. q3 is computed to double precision.
Q3_SH=$(python3 -c 'import math; q2=20.0; q23=-math.degrees(math.asin(0.45*math.sin(math.radians(q2))/0.48)); print(repr(q23-q2))')
check "fk shoulder-singular pose (dh = 0)" '
assert d["singular"] == {"arm": False, "wrist": False, "shoulder": True}, d["singular"]
near(d["distance"]["shoulder_mm"], 0.0, 1e-9, "distance.shoulder_mm")
near(d["detJ"], 0.0, 1e-12, "detJ")
' fk 30 20 "$Q3_SH" 40 30 50

check "fk arm-extended pose (E1 = 0)" '
assert d["singular"]["arm"] and not d["singular"]["wrist"] and not d["singular"]["shoulder"], d["singular"]
near(d["distance"]["arm_deg"], 0.0, 1e-9, "distance.arm_deg")
' fk 10 30 0 20 40 0

check "fk output fields and types" '
want = ["p_mm", "R", "quat_wxyz", "rpy_deg", "detJ", "manipulability", "singular", "distance"]
assert list(d.keys()) == want, "keys %r" % list(d.keys())
assert sorted(d["distance"].keys()) == ["arm_deg", "shoulder_mm", "wrist_deg"], d["distance"]
assert all(isinstance(v, bool) for v in d["singular"].values()), d["singular"]
' fk 12 -34 56 -78 90 -123

check "fk quaternion and rpy describe R" '
R = d["R"]
near(norm(d["quat_wxyz"]), 1.0, 1e-12, "|quat|")
assert d["quat_wxyz"][0] >= 0, "quaternion sign: w < 0"
mnear(quat_to_R(d["quat_wxyz"]), R, 1e-12, "R(quat)")
mnear(rpy_to_R(*d["rpy_deg"]), R, 1e-12, "R(rpy)")
mnear(matmul(R, transpose(R)), [[1,0,0],[0,1,0],[0,0,1]], 1e-12, "R R^T")
' fk 12 -34 56 -78 90 -123

check "fk negative angles equal the same call after --" '
e = tool("fk", "--", "0", "15", "100", "0", "-25", "0")
assert e == d, "%r != %r" % (e, d)
' fk 0 15 100 0 -25 0

check "fk option before the positionals" '
e = tool("fk", "-5", "-15", "-100", "-7", "-25", "-1.5", "--tcp", "1", "-2", "3", "-4", "5", "-6")
assert e == d, "%r != %r" % (e, d)
' fk --tcp 1 -2 3 -4 5 -6 -5 -15 -100 -7 -25 -1.5

# ---- fk --tcp ----------------------------------------------------------------

check "fk --tcp 0 0 100 shifts along the flange Z" '
vnear(d["p_mm"], [0, 721.496, 548.810], 1e-3, "p_mm")
mnear(d["R"], [[1,0,0],[0,0,1],[0,-1,0]], 1e-9, "R")
rnear(d["detJ"], 4.957881e-2, 1e-6, "detJ (independent of the point)")
' fk 0 15 100 0 -25 0 --tcp 0 0 100 0 0 0

check "fk --tcp with rotation: p + R t and R Rz Ry Rx" '
f = fk(Q)
t, rpy = TCP[:3], TCP[3:]
p_want = [a + b for a, b in zip(f["p_mm"], matvec(f["R"], t))]
vnear(d["p_mm"], p_want, 1e-9, "p_mm")
mnear(d["R"], matmul(f["R"], rpy_to_R(*rpy)), 1e-12, "R")
rnear(d["detJ"], f["detJ"], 1e-12, "detJ")
assert d["singular"] == f["singular"], "singularity flags changed with the tool"
' fk 25 -40 70 50 60 -30 --tcp 10 -20 30 15 -25 40

check "fk --tcp zero equals no --tcp" '
assert d == fk(Q), "identity tool changed the result"
' fk 25 -40 70 50 60 -30 --tcp 0 0 0 0 0 0

# ---- ikvel: reproduce the commanded twist --------------------------------------

check "ikvel dls at the working pose reproduces the twist" '
assert d["lambda"] == 0.0, "lambda %r at a regular pose" % d["lambda"]
rnear(d["detJ"], 4.957881e-2, 1e-6, "detJ")
twist_ok(fd_twist(Q, d["qdot_deg_s"]), X)
' ikvel --method dls 0 15 100 0 -25 0 10 -5 8 3 -2 4

check "ikvel adjoint at the working pose reproduces the twist (exact)" '
assert d["case"] == "exact", "case %r" % d["case"]
assert d["lambda"] is None, "lambda %r for adjoint" % d["lambda"]
assert d["sigma"] == 1, "sigma %r with det J > 0" % d["sigma"]
assert d["b"] > 0, "b %r" % d["b"]
twist_ok(fd_twist(Q, d["qdot_deg_s"]), X)
' ikvel --method adjoint 0 15 100 0 -25 0 10 -5 8 3 -2 4

check "ikvel adjoint equals dls at a regular pose" '
e = tool("ikvel", "--method", "dls", *[num(v) for v in Q + X])
vnear(d["qdot_deg_s"], e["qdot_deg_s"], 1e-9, "qdot_deg_s")
' ikvel --method adjoint 0 15 100 0 -25 0 10 -5 8 3 -2 4

check "ikvel dls, negative det, other pose" '
assert d["detJ"] < 0, "detJ %r" % d["detJ"]
twist_ok(fd_twist(Q, d["qdot_deg_s"]), X)
' ikvel --method dls -35 20 -95 40 50 120 -12 7 -9 -4 6 -3

check "ikvel adjoint, negative det: sigma -1 and exact" '
assert d["detJ"] < 0 and d["sigma"] == -1, "detJ %r sigma %r" % (d["detJ"], d["sigma"])
assert d["case"] == "exact", "case %r" % d["case"]
twist_ok(fd_twist(Q, d["qdot_deg_s"]), X)
' ikvel --method adjoint -35 20 -95 40 50 120 -12 7 -9 -4 6 -3 --qdot-max 600 --v-max 250

check "ikvel dls with --tcp reproduces the TCP twist" '
twist_ok(fd_twist(Q, d["qdot_deg_s"], TCP), X)
' ikvel --method dls 25 -40 70 50 60 -30 15 5 -10 2 -3 1 --tcp 10 -20 130 15 -25 40

check "ikvel adjoint with --tcp reproduces the TCP twist" '
assert d["case"] == "exact", "case %r" % d["case"]
twist_ok(fd_twist(Q, d["qdot_deg_s"], TCP), X)
' ikvel --method adjoint 25 -40 70 50 60 -30 15 5 -10 2 -3 1 --tcp 10 -20 130 15 -25 40 --qdot-max 600

check "ikvel --tcp changes the answer (the point matters)" '
e = tool("ikvel", "--method", "dls", *[num(v) for v in Q + X])
assert max(abs(a - b) for a, b in zip(d["qdot_deg_s"], e["qdot_deg_s"])) > 1e-3, "same qdot with and without tool"
' ikvel --method dls 25 -40 70 50 60 -30 15 5 -10 2 -3 1 --tcp 10 -20 130 15 -25 40

# restriction (6.52)/(6.54): direction kept, speed cut to qdot_max v / v_max
check "ikvel adjoint restricted: direction exact, speed bounded" '
assert d["case"] == "restricted", "case %r" % d["case"]
k = parallel_scale(fd_twist(Q, d["qdot_deg_s"]), X)
assert 0 < k < 1, "scale %r not in (0, 1)" % k
x_si = [c / 1000 for c in X[:3]] + [c * D2R for c in X[3:]]
bound = float(OPT["--qdot-max"][0]) * D2R * norm(x_si) / (float(OPT["--v-max"][0]) / 1000)
near(norm([c * D2R for c in d["qdot_deg_s"]]), bound, 1e-9 * bound, "||qdot|| [rad/s] at the bound")
' ikvel --method adjoint 0 15 100 0 -25 0 10 -5 8 3 -2 4 --qdot-max 5 --v-max 250

check "ikvel adjoint default parameters restrict near the wrist singularity" '
assert d["case"] == "restricted", "case %r" % d["case"]
k = parallel_scale(fd_twist(Q, d["qdot_deg_s"]), X)
assert 0 < k < 1, "scale %r" % k
' ikvel --method adjoint 0 10 80 0 -0.5 0 10 -5 8 3 -2 4

# damping (6.34)
check "ikvel dls damping near the wrist singularity follows (6.34)" '
w = abs(d["detJ"])
assert 0 < w < 4e-3, "detJ %r not below the default w_t" % d["detJ"]
rnear(d["lambda"], 1e-3 * (1 - w / 4e-3) ** 2, 1e-12, "lambda")
' ikvel --method dls 0 10 80 0 -0.5 0 10 -5 8 3 -2 4

check "ikvel dls --lambda0 --wt follow (6.34)" '
w = abs(d["detJ"])
rnear(d["lambda"], 0.02 * (1 - w / 0.1) ** 2, 1e-12, "lambda")
' ikvel --method dls 0 15 100 0 -25 0 10 -5 8 3 -2 4 --lambda0 0.02 --wt 0.1

check "ikvel dls at the home pose (all three singular): damped, finite" '
assert d["lambda"] == 1e-3, "lambda %r" % d["lambda"]
assert all(math.isfinite(v) for v in d["qdot_deg_s"]), d["qdot_deg_s"]
' ikvel --method dls 0 0 0 0 0 0 10 0 5 0 0 3

# at the wrist singularity (thesis 6.4.5)
check "ikvel adjoint type A at 0,10,80,0,0,0: self-motion of W1/W3" '
assert d["case"] == "type_a", "case %r" % d["case"]
qd = d["qdot_deg_s"]
vnear([qd[0], qd[1], qd[2], qd[4]], [0, 0, 0, 0], 1e-12, "qdot of S1 S2 E1 W2")
assert abs(qd[3]) > 1e-3, "no self-motion: %r" % qd
near(qd[3], -qd[5], 1e-9, "W1 rate = -W3 rate (c5 = 1)")
twist_ok(fd_twist(Q, qd), [0] * 6, 1e-6, "TCP twist of the self-motion")
' ikvel --method adjoint 0 10 80 0 0 0 10 0 0 0 0 0

check "ikvel adjoint type B at 0,10,80,0,0,0: motion along the command" '
assert d["case"] == "type_b", "case %r" % d["case"]
k = parallel_scale(fd_twist(Q, d["qdot_deg_s"]), X)
assert 0 < k <= 1 + 1e-9, "scale %r" % k
' ikvel --method adjoint 0 10 80 0 0 0 0 5 10 3 2 0

check "ikvel zero twist: zero rates (adjoint)" '
assert d["case"] == "zero", "case %r" % d["case"]
vnear(d["qdot_deg_s"], [0] * 6, 0.0, "qdot_deg_s")
' ikvel --method adjoint 0 15 100 0 -25 0 0 0 0 0 0 0

check "ikvel zero twist: zero rates (dls)" '
vnear(d["qdot_deg_s"], [0] * 6, 0.0, "qdot_deg_s")
' ikvel --method dls 0 15 100 0 -25 0 0 0 0 0 0 0

check "ikvel output fields" '
assert list(d.keys()) == ["qdot_deg_s", "lambda", "detJ"], list(d.keys())
assert len(d["qdot_deg_s"]) == 6
e = tool("ikvel", "--method", "adjoint", *[num(v) for v in Q + X])
assert list(e.keys()) == ["qdot_deg_s", "lambda", "detJ", "case", "sigma", "b"], list(e.keys())
' ikvel --method dls 0 15 100 0 -25 0 10 -5 8 3 -2 4

check "ikvel --method=adjoint and options after the positionals" '
assert d["case"] in ("exact", "restricted"), d["case"]
' ikvel 0 15 100 0 -25 0 -1 -2 -3 -4 -5 -6 --method=adjoint --qdot-max 100 --v-max 300

# ---- bad input: exit 2, one line on stderr ------------------------------------

usage_error "no arguments"
usage_error "unknown subcommand" frobnicate 1 2 3
usage_error "unknown option" fk 0 0 0 0 0 0 --frobnicate
usage_error "fk without angles" fk
usage_error "fk with 5 angles" fk 1 2 3 4 5
usage_error "fk with 7 angles" fk 1 2 3 4 5 6 7
usage_error "fk with a word" fk 1 2 3 abc 5 6
usage_error "fk with trailing garbage" fk 1 2 3 4deg 5 6
usage_error "fk with an empty argument" fk 1 2 3 "" 5 6
usage_error "fk with nan" fk 1 2 3 nan 5 6
usage_error "fk with NaN" fk 1 2 NaN 4 5 6
usage_error "fk with inf" fk 1 2 3 inf 5 6
usage_error "fk with -inf" fk 1 2 3 -inf 5 6
usage_error "fk with overflow 1e999" fk 1 2 3 1e999 5 6
usage_error "fk with -1e999" fk 1 2 3 -1e999 5 6
usage_error "fk --tcp with 5 values" fk 0 0 0 0 0 0 --tcp 1 2 3 4 5
usage_error "fk --tcp with 7 values" fk 0 0 0 0 0 0 --tcp 1 2 3 4 5 6 7
usage_error "fk --tcp without values" fk 0 0 0 0 0 0 --tcp
usage_error "fk --tcp with nan" fk 0 0 0 0 0 0 --tcp 1 2 3 nan 5 6
usage_error "fk --tcp with a word" fk 0 0 0 0 0 0 --tcp 1 2 x 4 5 6
usage_error "fk --tcp given twice" fk 0 0 0 0 0 0 --tcp 1 2 3 4 5 6 --tcp 1 2 3 4 5 6
usage_error "fk with a dls option" fk 0 0 0 0 0 0 --lambda0 1
usage_error "ikvel without --method" ikvel 0 0 0 0 0 0 1 2 3 4 5 6
usage_error "ikvel unknown method" ikvel --method newton 0 15 100 0 -25 0 1 2 3 4 5 6
usage_error "ikvel --method given twice" ikvel --method dls --method adjoint 0 15 100 0 -25 0 1 2 3 4 5 6
usage_error "ikvel --method without value" ikvel 0 15 100 0 -25 0 1 2 3 4 5 6 --method
usage_error "ikvel with 11 numbers" ikvel --method dls 0 15 100 0 -25 0 1 2 3 4 5
usage_error "ikvel with 13 numbers" ikvel --method dls 0 15 100 0 -25 0 1 2 3 4 5 6 7
usage_error "ikvel with 6 numbers" ikvel --method dls 0 15 100 0 -25 0
usage_error "ikvel with nan in the twist" ikvel --method dls 0 15 100 0 -25 0 1 2 nan 4 5 6
usage_error "ikvel with inf in the twist" ikvel --method adjoint 0 15 100 0 -25 0 1 2 3 4 5 inf
usage_error "ikvel with nan in the joints" ikvel --method adjoint nan 15 100 0 -25 0 1 2 3 4 5 6
usage_error "ikvel with a word" ikvel --method adjoint 0 15 100 0 -25 0 1 2 three 4 5 6
usage_error "ikvel --lambda0 negative" ikvel --method dls --lambda0 -1 0 15 100 0 -25 0 1 2 3 4 5 6
usage_error "ikvel --lambda0 nan" ikvel --method dls --lambda0 nan 0 15 100 0 -25 0 1 2 3 4 5 6
usage_error "ikvel --wt negative" ikvel --method dls --wt -0.1 0 15 100 0 -25 0 1 2 3 4 5 6
usage_error "ikvel --wt zero" ikvel --method dls --wt 0 0 15 100 0 -25 0 1 2 3 4 5 6
usage_error "ikvel --wt inf" ikvel --method dls --wt inf 0 15 100 0 -25 0 1 2 3 4 5 6
usage_error "ikvel --qdot-max zero" ikvel --method adjoint --qdot-max 0 0 15 100 0 -25 0 1 2 3 4 5 6
usage_error "ikvel --qdot-max word" ikvel --method adjoint --qdot-max fast 0 15 100 0 -25 0 1 2 3 4 5 6
usage_error "ikvel --v-max negative" ikvel --method adjoint --v-max -5 0 15 100 0 -25 0 1 2 3 4 5 6
usage_error "ikvel --v-max nan" ikvel --method adjoint --v-max nan 0 15 100 0 -25 0 1 2 3 4 5 6
usage_error "ikvel --qdot-max with dls" ikvel --method dls --qdot-max 50 0 15 100 0 -25 0 1 2 3 4 5 6
usage_error "ikvel --lambda0 with adjoint" ikvel --method adjoint --lambda0 0.1 0 15 100 0 -25 0 1 2 3 4 5 6
usage_error "ikvel --tcp with 5 values" ikvel --method dls 0 15 100 0 -25 0 1 2 3 4 5 6 --tcp 1 2 3 4 5
usage_error "ikvel --tcp with inf" ikvel --method dls 0 15 100 0 -25 0 1 2 3 4 5 6 --tcp 1 2 3 4 5 inf
usage_error "'-.5' (minus, no leading digit)" fk -.5 0 0 0 0 0

# a valid-looking input the kinematics refuses: exit 1, one line
fails 1 "ikvel dls undamped at a singular pose" ikvel --method dls --lambda0 0 0 0 0 0 0 0 1 2 3 4 5 6

# ---- help ----------------------------------------------------------------------

helps "--help" --help
helps "-h" -h
helps "fk --help" fk --help
helps "ikvel --help" ikvel --help
helps "ikvel --help after incomplete arguments" ikvel --method dls 1 2 --help
helps "fk --help after a bad number" fk 1 x --help

echo "modicas-kin tests: $passed passed, $failed failed"
[[ $failed -eq 0 ]]
