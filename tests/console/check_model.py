#!/usr/bin/env python3
"""check_model.py - model.json (scripts/mjcf2json.py) against MuJoCo itself.

For a set of joint poses (zero, the joint limits' corners, seeded random
ones) every body, geom and site of model.json is placed by the chain the
JSON describes (this file's own forward kinematics, the contract view3d.js
follows: X_b = X_parent * (pos, quat) * joint rotation about axis through
pos) and compared with MuJoCo's mj_kinematics (build/bin/mjcf_fk, the
oracle): positions within 1e-9 m, rotation matrices within 1e-9. Also
checks that every MuJoCo body, geom and site is in the JSON and nothing
else, and that the joints come in qpos order.

Usage: check_model.py MODEL.xml MODEL.json MJCF_FK   (exit 0 pass, 1 fail)
"""
import json
import math
import random
import subprocess
import sys

TOL = 1e-9


def qmul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return [w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2]


def qmat(q):
    w, x, y, z = q
    return [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
            2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
            2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]


def rot(R, v):
    return [R[0] * v[0] + R[1] * v[1] + R[2] * v[2], R[3] * v[0] + R[4] * v[1] + R[5] * v[2],
            R[6] * v[0] + R[7] * v[1] + R[8] * v[2]]


def fk(model, q):
    """{kind: {name: (p, R)}} for body, geom, site."""
    out = {"body": {}, "geom": {}, "site": {}}
    pose = {}
    counts = {"geom": 0, "site": 0}
    for i, b in enumerate(model["bodies"]):
        if b["parent"] is None:
            p, qt = [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]
        else:
            pp, pq = pose[b["parent"]]
            p = [pp[k] + v for k, v in enumerate(rot(qmat(pq), b["pos"]))]
            qt = qmul(pq, b["quat"])
            j = b["joint"]
            if j is not None:
                ang = q[j["qpos"]]
                anchor = [p[k] + v for k, v in enumerate(rot(qmat(qt), j["pos"]))]
                if j["type"] == "hinge":
                    s = math.sin(ang / 2)
                    qt = qmul(qt, [math.cos(ang / 2)] + [a * s for a in j["axis"]])
                    p = [anchor[k] - v for k, v in enumerate(rot(qmat(qt), j["pos"]))]
                else:
                    p = [p[k] + ang * v for k, v in enumerate(rot(qmat(qt), j["axis"]))]
        pose[b["name"]] = (p, qt)
        out["body"][b["name"]] = (p, qmat(qt))
        for kind in ("geom", "site"):
            for e in b[kind + "s"]:
                ep = [p[k] + v for k, v in enumerate(rot(qmat(qt), e["pos"]))]
                name = e["name"] or "#%d" % counts[kind]
                out[kind][name] = (ep, qmat(qmul(qt, e["quat"])))
                counts[kind] += 1
    return out


def main(argv):
    if len(argv) != 4:
        sys.stdout.write(__doc__)
        return 2
    model = json.load(open(argv[2]))
    nq = len(model["joints"])
    ranges = []
    for b in model["bodies"]:
        if b["joint"] is not None:
            ranges.append(b["joint"]["range"])
    if [b["joint"]["qpos"] for b in model["bodies"] if b["joint"]] != list(range(nq)):
        print("FAIL joints not in qpos order")
        return 1
    rnd = random.Random(20261216)
    poses = [[0.0] * nq, [r[0] for r in ranges], [r[1] for r in ranges],
             [0.0, math.radians(30), math.radians(90), 0.0, math.radians(60), 0.0]]
    poses += [[rnd.uniform(r[0], r[1]) for r in ranges] for _ in range(8)]
    text = "".join(" ".join("%.17g" % v for v in p) + "\n" for p in poses)
    res = subprocess.run([argv[3], argv[1]], input=text, capture_output=True, text=True)
    if res.returncode != 0:
        print("FAIL mjcf_fk exit %d: %s" % (res.returncode, res.stderr.strip()))
        return 1
    lines = res.stdout.splitlines()
    if len(lines) != len(poses):
        print("FAIL mjcf_fk gave %d poses for %d" % (len(lines), len(poses)))
        return 1
    worst = {"p": 0.0, "R": 0.0}
    fails = 0
    n_cmp = 0
    for q, line in zip(poses, lines):
        ref = json.loads(line)
        mine = fk(model, q)
        for kind in ("body", "geom", "site"):
            if set(ref[kind]) != set(mine[kind]):
                print("FAIL %s names differ: MuJoCo only %s, JSON only %s" % (
                    kind, sorted(set(ref[kind]) - set(mine[kind])),
                    sorted(set(mine[kind]) - set(ref[kind]))))
                return 1
            for name, r in ref[kind].items():
                p, R = mine[kind][name]
                dp = max(abs(a - b) for a, b in zip(p, r["p"]))
                dR = max(abs(a - b) for a, b in zip(R, r["R"]))
                worst["p"] = max(worst["p"], dp)
                worst["R"] = max(worst["R"], dR)
                n_cmp += 1
                if dp > TOL or dR > TOL:
                    fails += 1
                    if fails <= 10:
                        print("FAIL %s %s at q=%s: |dp| %.3g m, |dR| %.3g" % (
                            kind, name, ["%.3f" % v for v in q], dp, dR))
    print("model.json vs MuJoCo: %d poses, %d frames compared, max |dp| %.3g m, max |dR| %.3g, "
          "%d over %.0e" % (len(poses), n_cmp, worst["p"], worst["R"], fails, TOL))
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
