#!/usr/bin/env python3
"""mjcf2json.py - the arm's geometry for the console's 3D view, from the MJCF.

Reads a MuJoCo model (sim_hal/models/pa10_6c.xml) and writes model.json
(build/share/modicas/console/model.json, served by modicas-console at
/model.json): every body with its parent, its pose in the parent frame, its
joint and its geoms and sites, in MuJoCo's own body order (depth first, the
world first), SI units (m, rad), quaternions w x y z.

  {"format": "modicas-model/1", "model": "pa10_6c", "units": "SI",
   "joints": ["S1", ...],                 # hinge/slide joints in qpos order
   "bodies": [{"name": "world", "parent": null, "pos": [0,0,0],
               "quat": [1,0,0,0], "mocap": false, "joint": null,
               "geoms": [...], "sites": [...]},
              {"name": "S1_link", "parent": "base", ...,
               "joint": {"name": "S1", "type": "hinge", "axis": [0,0,1],
                         "pos": [0,0,0], "range": [-3.09, 3.09], "qpos": 0}}, ...]}
  geom: {"name", "type" (plane|sphere|capsule|cylinder|box|ellipsoid),
         "size" (MuJoCo's: radius / half-lengths; capsule and cylinder
         [radius, half-length] along the geom's z), "pos", "quat", "rgba",
         "group"}
  site: {"name", "pos", "quat", "size", "rgba", "group"}

A body's world pose at joint angles q: X_b = X_parent * (pos, quat), then
the joint turns the body about `axis` through `pos` (both in the body's
frame) by q[qpos] (MuJoCo's mj_kinematics). `fromto` is converted as MuJoCo
does (the geom's z along from - to, the minimal rotation from +z). The
check against MuJoCo's own forward kinematics is tests/console/check_model.py.

Supported: pos, quat, axisangle, xyaxes, zaxis and euler (eulerseq)
orientations, <compiler angle="radian|degree">, <default> classes with
childclass/class, geom fromto. Unsupported elements (include, frame,
replicate, free joints in the arm chain) exit 2 with a message.

Usage: mjcf2json.py MODEL.xml OUT.json   (exit 0 written, 2 bad input)
"""
import json
import math
import sys
import xml.etree.ElementTree as ET


def die(msg):
    sys.stderr.write("mjcf2json: %s\n" % msg)
    sys.exit(2)


def nums(s, n=None, what="value"):
    v = [float(x) for x in s.split()]
    if n is not None and len(v) != n:
        die("%s: expected %d numbers, got '%s'" % (what, n, s))
    return v


def qmul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return [w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2]


def qnorm(q):
    n = math.sqrt(sum(c * c for c in q))
    if n == 0:
        die("zero quaternion")
    return [c / n for c in q]


def qaxis(axis, ang):
    n = math.sqrt(sum(c * c for c in axis))
    if n == 0:
        die("zero rotation axis")
    s = math.sin(ang / 2) / n
    return [math.cos(ang / 2), axis[0] * s, axis[1] * s, axis[2] * s]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def unit(v):
    n = math.sqrt(sum(c * c for c in v))
    if n == 0:
        die("zero vector")
    return [c / n for c in v]


def mat2quat(R):
    """Row-major 3x3 (columns = the frame's axes) -> w x y z, as mju_mat2Quat."""
    t = R[0] + R[4] + R[8]
    if t > 0:
        s = math.sqrt(t + 1.0) * 2
        q = [0.25 * s, (R[7] - R[5]) / s, (R[2] - R[6]) / s, (R[3] - R[1]) / s]
    elif R[0] > R[4] and R[0] > R[8]:
        s = math.sqrt(1.0 + R[0] - R[4] - R[8]) * 2
        q = [(R[7] - R[5]) / s, 0.25 * s, (R[1] + R[3]) / s, (R[2] + R[6]) / s]
    elif R[4] > R[8]:
        s = math.sqrt(1.0 + R[4] - R[0] - R[8]) * 2
        q = [(R[2] - R[6]) / s, (R[1] + R[3]) / s, 0.25 * s, (R[5] + R[7]) / s]
    else:
        s = math.sqrt(1.0 + R[8] - R[0] - R[4]) * 2
        q = [(R[3] - R[1]) / s, (R[2] + R[6]) / s, (R[5] + R[7]) / s, 0.25 * s]
    return qnorm(q)


def z2vec(v):
    """The minimal rotation taking +z to v (MuJoCo's mju_quatZ2Vec)."""
    v = unit(v)
    z = [0.0, 0.0, 1.0]
    a = cross(z, v)
    s = math.sqrt(sum(c * c for c in a))
    c = v[2]
    if s < 1e-10:
        return [1.0, 0.0, 0.0, 0.0] if c > 0 else [0.0, 1.0, 0.0, 0.0]
    ang = math.atan2(s, c)
    return qaxis([a[0] / s, a[1] / s, a[2] / s], ang)


class Ctx:
    def __init__(self, root):
        comp = root.find("compiler")
        self.radian = comp is not None and comp.get("angle", "degree") == "radian"
        self.eulerseq = comp.get("eulerseq", "xyz") if comp is not None else "xyz"
        # default classes: name -> {tag: {attr: value}}
        self.classes = {}
        d = root.find("default")
        if d is not None:
            self._defaults(d, "main", {})

    def _defaults(self, el, name, inherited):
        mine = {k: dict(v) for k, v in inherited.items()}
        for child in el:
            if child.tag == "default":
                continue
            mine.setdefault(child.tag, {}).update(child.attrib)
        self.classes[name] = mine
        for child in el:
            if child.tag == "default":
                self._defaults(child, child.get("class", "main"), mine)

    def angle(self, a):
        return a if self.radian else a * math.pi / 180.0

    def attrs(self, el, cls):
        a = dict(self.classes.get(el.get("class", cls), {}).get(el.tag, {}))
        a.update(el.attrib)
        return a

    def orient(self, a, what):
        if "quat" in a:
            return qnorm(nums(a["quat"], 4, what + " quat"))
        if "axisangle" in a:
            v = nums(a["axisangle"], 4, what + " axisangle")
            return qaxis(v[:3], self.angle(v[3]))
        if "xyaxes" in a:
            v = nums(a["xyaxes"], 6, what + " xyaxes")
            x = unit(v[:3])
            y = v[3:]
            d = sum(x[i] * y[i] for i in range(3))
            y = unit([y[i] - d * x[i] for i in range(3)])
            z = cross(x, y)
            R = [x[0], y[0], z[0], x[1], y[1], z[1], x[2], y[2], z[2]]
            return mat2quat(R)
        if "zaxis" in a:
            return z2vec(nums(a["zaxis"], 3, what + " zaxis"))
        if "euler" in a:
            v = nums(a["euler"], 3, what + " euler")
            q = [1.0, 0.0, 0.0, 0.0]
            for i, ax in enumerate(self.eulerseq):
                e = {"x": [1, 0, 0], "y": [0, 1, 0], "z": [0, 0, 1]}[ax.lower()]
                r = qaxis(e, self.angle(v[i]))
                # lower case: moving axes (post-multiply), upper: fixed (pre)
                q = qmul(q, r) if ax.islower() else qmul(r, q)
            return qnorm(q)
        return [1.0, 0.0, 0.0, 0.0]


def rgba_of(a):
    return nums(a["rgba"], 4, "rgba") if "rgba" in a else [0.5, 0.5, 0.5, 1.0]


def geom_of(ctx, el, cls):
    a = ctx.attrs(el, cls)
    typ = a.get("type", "sphere")
    if typ not in ("plane", "sphere", "capsule", "cylinder", "box", "ellipsoid"):
        die("geom %s: type %s not supported" % (a.get("name", "?"), typ))
    size = nums(a.get("size", "0 0 0"))
    if "fromto" in a:
        ft = nums(a["fromto"], 6, "fromto")
        p0, p1 = ft[:3], ft[3:]
        # MuJoCo's geom z points from `to` back to `from` (checked against
        # mj_kinematics: the symmetric shapes look the same either way)
        d = [p0[i] - p1[i] for i in range(3)]
        half = math.sqrt(sum(c * c for c in d)) / 2
        pos = [(p0[i] + p1[i]) / 2 for i in range(3)]
        quat = z2vec(d)
        if typ in ("capsule", "cylinder"):
            size = [size[0], half]
        elif typ in ("box", "ellipsoid"):
            size = [size[0], size[1] if len(size) > 1 else size[0], half]
        else:
            die("geom %s: fromto with type %s" % (a.get("name", "?"), typ))
    else:
        pos = nums(a.get("pos", "0 0 0"), 3, "geom pos")
        quat = ctx.orient(a, "geom")
    return {"name": a.get("name", ""), "type": typ, "size": size, "pos": pos, "quat": quat,
            "rgba": rgba_of(a), "group": int(a.get("group", "0"))}


def site_of(ctx, el, cls):
    a = ctx.attrs(el, cls)
    return {"name": a.get("name", ""), "pos": nums(a.get("pos", "0 0 0"), 3, "site pos"),
            "quat": ctx.orient(a, "site"), "size": nums(a.get("size", "0.005"))[:3],
            "rgba": rgba_of(a), "group": int(a.get("group", "0"))}


def walk(ctx, el, parent, cls, out, joints):
    for child in el:
        if child.tag in ("include", "frame", "replicate", "composite", "flexcomp"):
            die("<%s> not supported" % child.tag)
    name = el.get("name", "world" if parent is None else "body%d" % len(out))
    a = ctx.attrs(el, cls) if parent is not None else {}
    body = {"name": name, "parent": parent,
            "pos": nums(a.get("pos", "0 0 0"), 3, "body pos") if parent else [0.0, 0.0, 0.0],
            "quat": ctx.orient(a, "body") if parent else [1.0, 0.0, 0.0, 0.0],
            "mocap": a.get("mocap", "false") == "true", "joint": None, "geoms": [], "sites": []}
    out.append(body)
    mycls = el.get("childclass", cls)
    js = [j for j in el if j.tag in ("joint", "freejoint")]
    if len(js) > 1:
        die("body %s: more than one joint" % name)
    for j in js:
        ja = ctx.attrs(j, mycls)
        typ = "free" if j.tag == "freejoint" else ja.get("type", "hinge")
        if typ not in ("hinge", "slide"):
            die("body %s: joint type %s not supported" % (name, typ))
        rng = nums(ja.get("range", "0 0"), 2, "range")
        if typ == "hinge":
            rng = [ctx.angle(r) for r in rng]
        body["joint"] = {"name": ja.get("name", ""), "type": typ,
                         "axis": unit(nums(ja.get("axis", "0 0 1"), 3, "axis")),
                         "pos": nums(ja.get("pos", "0 0 0"), 3, "joint pos"),
                         "range": rng, "qpos": len(joints)}
        joints.append(ja.get("name", ""))
    for g in el.findall("geom"):
        body["geoms"].append(geom_of(ctx, g, mycls))
    for s in el.findall("site"):
        body["sites"].append(site_of(ctx, s, mycls))
    for b in el.findall("body"):
        walk(ctx, b, name, mycls, out, joints)


def main(argv):
    if len(argv) != 3 or argv[1] in ("-h", "--help"):
        sys.stdout.write(__doc__)
        return 0 if len(argv) == 2 else 2
    try:
        root = ET.parse(argv[1]).getroot()
    except (OSError, ET.ParseError) as e:
        die("%s: %s" % (argv[1], e))
    if root.tag != "mujoco":
        die("%s: not an MJCF file" % argv[1])
    ctx = Ctx(root)
    wb = root.find("worldbody")
    if wb is None:
        die("no <worldbody>")
    bodies, joints = [], []
    walk(ctx, wb, None, "main", bodies, joints)
    doc = {"format": "modicas-model/1", "model": root.get("model", ""), "units": "SI",
           "source": argv[1].rsplit("/", 1)[-1], "joints": joints, "bodies": bodies}
    with open(argv[2], "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
