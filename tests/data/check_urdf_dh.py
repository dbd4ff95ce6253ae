#!/usr/bin/python3
"""Consistency checks for the metrobot nominal robot models.

Run with Debian's interpreter (it has numpy):

    /usr/bin/python3 tests/data/check_urdf_dh.py [repo_root]

Checks
  1. URDF forward kinematics (origin xyz + rpy, R = Rz(yaw) Ry(pitch) Rx(roll),
     then rotation about the joint axis by q) versus the manufacturer's DH
     formulas at 200 random configurations within the joint limits:
       - Panda: modified (Craig) DH + flange 0.107 m along z  -> panda_link8
       - UR10e: standard DH; base_link -> base_link_inertia is Rz(pi);
         the fixed transform X = T_DH_end^-1 * T_tool0 is estimated, checked
         to be constant and to have zero translation (and reported).
  2. Joint names/limits/velocities/efforts against the published values.
  3. Self-collision of the primitive <collision> shapes: no pair of
     NON-adjacent bodies overlaps at the reference configurations
     (zero configuration; Panda also the "ready" pose). Links connected by
     fixed joints are merged into one body. Two approximations are used:
       a) the cylinders/spheres as written (surface sampling against the
          exact signed distance of the other shape),
       b) each cylinder inflated to a capsule (segment + radius), which is
          what many fast checkers use -- reported for information only,
          since inflating short wide cylinders (the base discs) to capsules
          is far too conservative.
     For adjacent bodies, the overlapping region must lie near the joint
     axis connecting them.
  4. Sanity of the marker body data/tools/markers7.yaml (7 points,
     non-coplanar, no three nearly colinear, no symmetric ambiguity).

Exit code 0 on success, 1 with messages on failure.
"""
import math
import os
import sys
import xml.etree.ElementTree as ET

import numpy as np

np.set_printoptions(precision=6, suppress=True)

FAILURES = []


def fail(msg):
    FAILURES.append(msg)
    print("FAIL: " + msg)


def ok(msg):
    print("ok:   " + msg)


# ---------------------------------------------------------------------------
# basic transforms
def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def rot_axis(axis, a):
    axis = np.asarray(axis, float)
    axis = axis / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(a) * K + (1 - math.cos(a)) * K @ K


def hom(R=None, p=None):
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    if p is not None:
        T[:3, 3] = p
    return T


def rpy_to_R(rpy):
    r, p, y = rpy
    return rot_z(y) @ rot_y(p) @ rot_x(r)


def origin_T(elem):
    xyz, rpy = [0.0] * 3, [0.0] * 3
    if elem is not None:
        xyz = [float(v) for v in elem.get("xyz", "0 0 0").split()]
        rpy = [float(v) for v in elem.get("rpy", "0 0 0").split()]
    return hom(rpy_to_R(rpy), xyz)


def inv(T):
    R, p = T[:3, :3], T[:3, 3]
    return hom(R.T, -R.T @ p)


# ---------------------------------------------------------------------------
# URDF model
class Joint:
    def __init__(self, e):
        self.name = e.get("name")
        self.type = e.get("type")
        self.parent = e.find("parent").get("link")
        self.child = e.find("child").get("link")
        self.T0 = origin_T(e.find("origin"))
        a = e.find("axis")
        self.axis = np.array([float(v) for v in a.get("xyz").split()]) if a is not None else np.array([1.0, 0, 0])
        lim = e.find("limit")
        self.limit = None
        if lim is not None:
            self.limit = tuple(float(lim.get(k)) for k in ("lower", "upper", "velocity", "effort"))

    @property
    def movable(self):
        return self.type in ("revolute", "continuous")

    def T(self, q):
        if self.type == "fixed":
            return self.T0
        if not self.movable:
            raise ValueError(f"unsupported joint type {self.type} ({self.name})")
        return self.T0 @ hom(rot_axis(self.axis, q))


class Shape:
    def __init__(self, e):
        self.T0 = origin_T(e.find("origin"))
        g = e.find("geometry")
        c, s = g.find("cylinder"), g.find("sphere")
        if c is not None:
            self.type, self.radius, self.length = "cylinder", float(c.get("radius")), float(c.get("length"))
        elif s is not None:
            self.type, self.radius, self.length = "sphere", float(s.get("radius")), 0.0
        else:
            raise ValueError("only cylinder/sphere collision primitives are supported by this check")


class Model:
    def __init__(self, path):
        root = ET.parse(path).getroot()
        self.path = path
        self.links = {l.get("name"): l for l in root.findall("link")}
        self.joints = [Joint(j) for j in root.findall("joint")]
        self.by_child = {j.child: j for j in self.joints}
        roots = [l for l in self.links if l not in self.by_child]
        if len(roots) != 1:
            raise ValueError(f"{path}: expected one root link, got {roots}")
        self.root = roots[0]
        for j in self.joints:
            if j.parent not in self.links or j.child not in self.links:
                raise ValueError(f"{path}: joint {j.name} references unknown link")
        self.shapes = {n: [Shape(c) for c in l.findall("collision")] for n, l in self.links.items()}
        self.visuals = {n: len(l.findall("visual")) for n, l in self.links.items()}
        self.inertial = {n: l.find("inertial") for n, l in self.links.items()}

    def chain(self, tip):
        js = []
        n = tip
        while n != self.root:
            j = self.by_child[n]
            js.append(j)
            n = j.parent
        return js[::-1]

    def movable_chain(self, tip):
        return [j for j in self.chain(tip) if j.movable]

    def link_poses(self, qmap):
        """World pose of every link; qmap: joint name -> q (missing = 0)."""
        poses = {self.root: np.eye(4)}
        pending = list(self.joints)
        while pending:
            rest = []
            for j in pending:
                if j.parent in poses:
                    poses[j.child] = poses[j.parent] @ j.T(qmap.get(j.name, 0.0))
                else:
                    rest.append(j)
            if len(rest) == len(pending):
                raise ValueError("kinematic tree is not connected")
            pending = rest
        return poses

    def fk(self, tip, q):
        names = [j.name for j in self.movable_chain(tip)]
        return self.link_poses(dict(zip(names, q)))[tip]


# ---------------------------------------------------------------------------
# DH formulas
def mdh(a, alpha, d, theta):
    """Modified (Craig) DH: Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)."""
    return hom(rot_x(alpha)) @ hom(p=[a, 0, 0]) @ hom(rot_z(theta)) @ hom(p=[0, 0, d])


def sdh(a, alpha, d, theta):
    """Standard DH: Rz(theta) Tz(d) Tx(a) Rx(alpha)."""
    return hom(rot_z(theta)) @ hom(p=[0, 0, d]) @ hom(p=[a, 0, 0]) @ hom(rot_x(alpha))


PANDA_MDH = [  # a_{i-1}, alpha_{i-1}, d_i
    (0.0, 0.0, 0.333),
    (0.0, -math.pi / 2, 0.0),
    (0.0, math.pi / 2, 0.316),
    (0.0825, math.pi / 2, 0.0),
    (-0.0825, -math.pi / 2, 0.384),
    (0.0, math.pi / 2, 0.0),
    (0.088, math.pi / 2, 0.0),
]
PANDA_FLANGE = 0.107


def panda_dh(q):
    T = np.eye(4)
    for (a, al, d), th in zip(PANDA_MDH, q):
        T = T @ mdh(a, al, d, th)
    return T @ hom(p=[0, 0, PANDA_FLANGE])


UR10E_SDH = [  # a, alpha, d
    (0.0, math.pi / 2, 0.1807),
    (-0.6127, 0.0, 0.0),
    (-0.57155, 0.0, 0.0),
    (0.0, math.pi / 2, 0.17415),
    (0.0, -math.pi / 2, 0.11985),
    (0.0, 0.0, 0.11655),
]


def ur10e_dh(q):
    T = np.eye(4)
    for (a, al, d), th in zip(UR10E_SDH, q):
        T = T @ sdh(a, al, d, th)
    return T


# ---------------------------------------------------------------------------
# published limits
PANDA_LIMITS = {
    "panda_joint1": (-2.8973, 2.8973, 2.1750, 87),
    "panda_joint2": (-1.7628, 1.7628, 2.1750, 87),
    "panda_joint3": (-2.8973, 2.8973, 2.1750, 87),
    "panda_joint4": (-3.0718, -0.0698, 2.1750, 87),
    "panda_joint5": (-2.8973, 2.8973, 2.6100, 12),
    "panda_joint6": (-0.0175, 3.7525, 2.6100, 12),
    "panda_joint7": (-2.8973, 2.8973, 2.6100, 12),
}
TWO_PI = 2 * math.pi
UR10E_LIMITS = {
    "shoulder_pan_joint": (-TWO_PI, TWO_PI, 2.0944, 330),
    "shoulder_lift_joint": (-TWO_PI, TWO_PI, 2.0944, 330),
    "elbow_joint": (-math.pi, math.pi, 3.1416, 150),
    "wrist_1_joint": (-TWO_PI, TWO_PI, 3.1416, 56),
    "wrist_2_joint": (-TWO_PI, TWO_PI, 3.1416, 56),
    "wrist_3_joint": (-TWO_PI, TWO_PI, 3.1416, 56),
}


def check_limits(model, tip, expected):
    chain = model.movable_chain(tip)
    names = [j.name for j in chain]
    if names != list(expected):
        fail(f"{model.path}: movable joints {names} != expected {list(expected)}")
        return
    bad = []
    for j in chain:
        if j.limit is None:
            bad.append(f"{j.name}: no <limit>")
            continue
        if any(abs(a - b) > 1e-9 for a, b in zip(j.limit, expected[j.name])):
            bad.append(f"{j.name}: limit {j.limit} != {expected[j.name]}")
        if np.linalg.norm(j.axis - np.array([0, 0, 1.0])) > 1e-12:
            bad.append(f"{j.name}: axis {j.axis} != 0 0 1")
    if bad:
        fail(f"{os.path.basename(model.path)}: " + "; ".join(bad))
    else:
        ok(f"{os.path.basename(model.path)}: {len(chain)} joints, axes and published limits match")


def random_q(chain, rng, n):
    lo = np.array([j.limit[0] for j in chain])
    hi = np.array([j.limit[1] for j in chain])
    return lo + (hi - lo) * rng.random((n, len(chain)))


def pose_err(A, B):
    dp = np.linalg.norm(A[:3, 3] - B[:3, 3])
    dR = np.linalg.norm(A[:3, :3] - B[:3, :3])
    return dp, dR


def check_panda_dh(model, rng, n=200, tol=1e-9):
    chain = model.movable_chain("panda_link8")
    Q = random_q(chain, rng, n)
    worst_p = worst_R = 0.0
    for q in Q:
        dp, dR = pose_err(model.fk("panda_link8", q), panda_dh(q))
        worst_p, worst_R = max(worst_p, dp), max(worst_R, dR)
    msg = f"panda: URDF panda_link8 vs modified DH + flange, {n} configs: max |dp| = {worst_p:.2e} m, max |dR|_F = {worst_R:.2e}"
    if worst_p > tol or worst_R > tol:
        fail(msg)
    else:
        ok(msg)
    # a known value: zero configuration flange position
    p0 = model.fk("panda_link8", np.zeros(7))[:3, 3]
    if np.linalg.norm(p0 - [0.088, 0.0, 0.926]) > 1e-9:
        fail(f"panda: flange at q=0 is {p0}, expected [0.088 0 0.926]")
    else:
        ok(f"panda: flange at q=0 = {p0}")


def check_ur10e_dh(model, rng, n=200, tol=1e-9):
    chain = model.movable_chain("tool0")
    # base_link -> base_link_inertia must be the fixed Rz(pi) of ur_description
    bj = model.by_child.get("base_link_inertia")
    if bj is None or bj.type != "fixed" or bj.parent != "base_link" or \
            np.linalg.norm(bj.T0 - hom(rot_z(math.pi))) > 1e-12:
        fail("ur10e: base_link -> base_link_inertia is not a fixed Rz(pi)")
    Tb = hom(rot_z(math.pi))
    Q = random_q(chain, rng, n)
    Xs = []
    for q in Q:
        T_urdf = model.fk("tool0", q)
        Xs.append(inv(Tb @ ur10e_dh(q)) @ T_urdf)
    Xs = np.array(Xs)
    X = Xs[0]
    spread = max(np.abs(Xi - X).max() for Xi in Xs)
    msg = f"ur10e: X = (Rz(pi) * T_DH)^-1 * T_tool0 constant over {n} configs: max spread {spread:.2e}"
    if spread > tol:
        fail(msg)
    else:
        ok(msg)
    print("      X =\n" + "\n".join("        " + str(r) for r in X))
    if np.linalg.norm(X[:3, 3]) > tol:
        fail(f"ur10e: tool0 origin is offset from the DH end frame by {X[:3, 3]}")
    else:
        ok("ur10e: tool0 origin coincides with the DH end frame (|p| = %.1e m)" % np.linalg.norm(X[:3, 3]))
    if np.linalg.norm(X[:3, :3] - np.eye(3)) > tol:
        print("      note: tool0 orientation differs from the DH end frame by the rotation above")
    else:
        ok("ur10e: tool0 orientation equals the DH end frame (X = identity)")
    p0 = model.fk("tool0", np.zeros(6))[:3, 3]
    exp = np.array([0.6127 + 0.57155, 0.17415 + 0.11655, 0.1807 - 0.11985])  # base_link frame (x flipped by Rz(pi))
    if np.linalg.norm(p0 - exp) > 1e-9:
        fail(f"ur10e: tool0 at q=0 is {p0}, expected {exp}")
    else:
        ok(f"ur10e: tool0 at q=0 (base_link frame) = {p0}")


# ---------------------------------------------------------------------------
# collision geometry
class WShape:
    """A shape placed in the world: frame T (shape axis = local z)."""

    def __init__(self, s, T):
        self.type, self.r, self.L, self.T = s.type, s.radius, s.length, T
        self.c = T[:3, 3]
        self.u = T[:3, 2]
        h = self.L / 2
        self.p0, self.p1 = self.c - h * self.u, self.c + h * self.u

    def sdf(self, P):
        """Exact signed distance of points P (N,3) to the solid shape."""
        D = P - self.c
        if self.type == "sphere":
            return np.linalg.norm(D, axis=1) - self.r
        R = self.T[:3, :3]
        L = D @ R  # local coordinates
        rad = np.hypot(L[:, 0], L[:, 1]) - self.r
        ax = np.abs(L[:, 2]) - self.L / 2
        out = np.hypot(np.maximum(rad, 0), np.maximum(ax, 0))
        return out + np.minimum(np.maximum(rad, ax), 0)

    def surface(self, step=0.003):
        R, c, r = self.T[:3, :3], self.c, self.r
        if self.type == "sphere":
            n = max(200, int(4 * math.pi * r * r / step ** 2))
            i = np.arange(n) + 0.5
            phi = np.arccos(1 - 2 * i / n)
            th = math.pi * (1 + 5 ** 0.5) * i
            P = r * np.stack([np.cos(th) * np.sin(phi), np.sin(th) * np.sin(phi), np.cos(phi)], 1)
            return P + c
        h = self.L / 2
        na = max(24, int(2 * math.pi * r / step))
        nz = max(2, int(self.L / step) + 1)
        ang = np.linspace(0, 2 * math.pi, na, endpoint=False)
        zs = np.linspace(-h, h, nz)
        A, Z = np.meshgrid(ang, zs)
        side = np.stack([r * np.cos(A).ravel(), r * np.sin(A).ravel(), Z.ravel()], 1)
        caps = []
        for rr in np.linspace(0, r, max(2, int(r / step) + 1)):
            k = max(1, int(2 * math.pi * rr / step))
            a = np.linspace(0, 2 * math.pi, k, endpoint=False)
            for zz in (-h, h):
                caps.append(np.stack([rr * np.cos(a), rr * np.sin(a), np.full(k, zz)], 1))
        P = np.vstack([side] + caps)
        return P @ R.T + c


def seg_dist(a0, a1, b0, b1, n=400):
    """Distance between segments [a0,a1] and [b0,b1] (dense sampling of the first, exact to the second)."""
    t = np.linspace(0, 1, n)[:, None]
    P = a0 + t * (a1 - a0)
    d = b1 - b0
    dd = d @ d
    if dd < 1e-18:
        return np.linalg.norm(P - b0, axis=1).min()
    s = np.clip(((P - b0) @ d) / dd, 0, 1)[:, None]
    return np.linalg.norm(P - (b0 + s * d), axis=1).min()


def body_map(model):
    """Merge links connected by fixed joints. Returns link->body and body adjacency (with joint)."""
    body = {model.root: model.root}
    order = [model.root]
    pending = list(model.joints)
    adj = {}
    while pending:
        rest = []
        for j in pending:
            if j.parent in body:
                if j.type == "fixed":
                    body[j.child] = body[j.parent]
                else:
                    body[j.child] = j.child
                    adj[frozenset((body[j.parent], j.child))] = j
                order.append(j.child)
            else:
                rest.append(j)
        pending = rest
    return body, adj


def world_shapes(model, qmap):
    poses = model.link_poses(qmap)
    body, _ = body_map(model)
    out = {}
    for link, shapes in model.shapes.items():
        for s in shapes:
            out.setdefault(body[link], []).append(WShape(s, poses[link] @ s.T0))
    return out, poses


def pair_distance_exact(A, B, step=0.003):
    """Approximate min distance (negative = penetration depth estimate) between two shape lists."""
    best = np.inf
    for a in A:
        Pa = a.surface(step)
        for b in B:
            Pb = b.surface(step)
            best = min(best, b.sdf(Pa).min(), a.sdf(Pb).min())
    return best


def pair_distance_capsule(A, B):
    best = np.inf
    for a in A:
        for b in B:
            d = min(seg_dist(a.p0, a.p1, b.p0, b.p1), seg_dist(b.p0, b.p1, a.p0, a.p1))
            best = min(best, d - a.r - b.r)
    return best


def overlap_points(A, B, step=0.004):
    pts = []
    for a in A:
        Pa = a.surface(step)
        for b in B:
            Pb = b.surface(step)
            pts.append(Pa[b.sdf(Pa) < 0])
            pts.append(Pb[a.sdf(Pb) < 0])
    pts = [p for p in pts if len(p)]
    return np.vstack(pts) if pts else np.zeros((0, 3))


def check_collisions(model, label, configs, margin=0.005, joint_zone=0.12):
    body, adj = body_map(model)
    names = [j.name for j in model.joints if j.movable]
    for cname, q in configs:
        qmap = dict(zip(names, q))
        W, poses = world_shapes(model, qmap)
        bodies = sorted(W, key=lambda b: list(body).index(b))
        worst = (np.inf, None)
        worst_c = (np.inf, None)
        bad, warn = [], []
        for i in range(len(bodies)):
            for k in range(i + 1, len(bodies)):
                a, b = bodies[i], bodies[k]
                key = frozenset((a, b))
                if key in adj:
                    # adjacent: overlap allowed only around the joint axis
                    j = adj[key]
                    P = overlap_points(W[a], W[b])
                    if len(P):
                        Tj = poses[j.parent] @ j.T0
                        o, u = Tj[:3, 3], Tj[:3, :3] @ (j.axis / np.linalg.norm(j.axis))
                        D = P - o
                        rad = np.linalg.norm(D - np.outer(D @ u, u), axis=1).max()
                        if rad > joint_zone:
                            bad.append(f"adjacent {a}/{b} overlap reaches {rad:.3f} m from {j.name} axis")
                    continue
                d = pair_distance_exact(W[a], W[b])
                dc = pair_distance_capsule(W[a], W[b])
                if d < worst[0]:
                    worst = (d, f"{a}/{b}")
                if dc < worst_c[0]:
                    worst_c = (dc, f"{a}/{b}")
                if d < margin:
                    bad.append(f"{a}/{b} cylinders: distance {d:.4f} m < {margin} m")
                if dc < margin:
                    warn.append(f"{a}/{b} capsule-inflated distance {dc:.4f} m")
        msg = (f"{label} {cname}: non-adjacent clearance min {worst[0]:.4f} m ({worst[1]}), "
               f"capsule-inflated min {worst_c[0]:.4f} m ({worst_c[1]})")
        if bad:
            fail(msg + "; " + "; ".join(bad))
        else:
            ok(msg)
        for w in warn:
            print("      note (informational, not a failure): " + w +
                  " (a checker that inflates every cylinder to a capsule would report contact here)")


def check_link_content(model, label, moving_links):
    bad = []
    for l in moving_links:
        if not model.shapes[l]:
            bad.append(f"{l}: no collision")
        if model.visuals[l] != len(model.shapes[l]):
            bad.append(f"{l}: {model.visuals[l]} visuals vs {len(model.shapes[l])} collisions")
        ine = model.inertial[l]
        if ine is None:
            bad.append(f"{l}: no inertial")
            continue
        m = float(ine.find("mass").get("value"))
        I = ine.find("inertia")
        v = {k: float(I.get(k)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        M = np.array([[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]], [v["ixz"], v["iyz"], v["izz"]]])
        ev = np.linalg.eigvalsh(M)
        if m <= 0 or ev.min() <= 0 or ev[2] > ev[0] + ev[1] + 1e-9:
            bad.append(f"{l}: implausible inertial (m={m}, principal moments {ev})")
    if bad:
        fail(f"{label}: " + "; ".join(bad))
    else:
        ok(f"{label}: every moving link has collision + matching visual + physical inertial")


# ---------------------------------------------------------------------------
# marker body
def load_markers(path):
    pts = []
    in_list = False
    for line in open(path):
        s = line.split("#", 1)[0].strip()
        if not s:
            continue
        if s == "markers:":
            in_list = True
            continue
        if in_list and s.startswith("- ["):
            pts.append([float(v) for v in s[3:].rstrip("]").split(",")])
        elif in_list:
            raise ValueError(f"unexpected line in {path}: {line!r}")
    return np.array(pts)


def check_markers(path):
    label = os.path.basename(path)
    if not os.path.exists(path):
        print(f"skip: {path} not found")
        return
    P = load_markers(path)
    bad = []
    if P.shape != (7, 3):
        fail(f"{label}: expected 7 points, got shape {P.shape}")
        return
    if P[:, 2].min() < 0.03:
        bad.append(f"min z {P[:, 2].min():.3f} < 0.03")
    C = P - P.mean(0)
    sv = np.linalg.svd(C, compute_uv=False)
    if sv[2] / sv[0] < 0.1:
        bad.append(f"nearly coplanar (singular values {sv})")
    diam = max(np.linalg.norm(a - b) for a in P for b in P)
    if not 0.14 <= diam <= 0.21:
        bad.append(f"extent {diam:.3f} m not within ~0.15-0.2 m")
    # colinearity: smallest distance of any point to the line through two others
    worst_h = np.inf
    for i in range(7):
        for j in range(i + 1, 7):
            for k in range(7):
                if k in (i, j):
                    continue
                u = P[j] - P[i]
                h = np.linalg.norm(np.cross(u, P[k] - P[i])) / np.linalg.norm(u)
                worst_h = min(worst_h, h)
    if worst_h < 0.015:
        bad.append(f"three markers nearly colinear (min offset {worst_h:.4f} m)")
    # ambiguity: all pairwise distances distinct -> no non-trivial self-matching
    d = sorted(np.linalg.norm(P[i] - P[j]) for i in range(7) for j in range(i + 1, 7))
    gap = min(b - a for a, b in zip(d, d[1:]))
    if gap < 0.002:
        bad.append(f"two inter-marker distances within {gap * 1000:.1f} mm (pose ambiguity risk)")
    msg = (f"{label}: 7 markers, extent {diam:.3f} m, z in [{P[:, 2].min():.3f}, {P[:, 2].max():.3f}], "
           f"planarity sv3/sv1 {sv[2] / sv[0]:.2f}, min point-line offset {worst_h * 1000:.1f} mm, "
           f"min distance gap {gap * 1000:.1f} mm")
    if bad:
        fail(msg + "; " + "; ".join(bad))
    else:
        ok(msg)


# ---------------------------------------------------------------------------
def main():
    here = os.path.dirname(os.path.abspath(__file__))
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.normpath(os.path.join(here, "..", ".."))
    rng = np.random.default_rng(20240601)

    panda = Model(os.path.join(root, "data", "robots", "panda.urdf"))
    ur = Model(os.path.join(root, "data", "robots", "ur10e.urdf"))

    print("== Panda ==")
    check_limits(panda, "panda_link8", PANDA_LIMITS)
    check_panda_dh(panda, rng)
    check_link_content(panda, "panda", [f"panda_link{i}" for i in range(1, 8)])
    check_collisions(panda, "panda", [("q=0", [0.0] * 7),
                                      ("q=ready", [0, -0.785, 0, -2.356, 0, 1.571, 0.785])])

    print("== UR10e ==")
    check_limits(ur, "tool0", UR10E_LIMITS)
    check_ur10e_dh(ur, rng)
    check_link_content(ur, "ur10e", ["shoulder_link", "upper_arm_link", "forearm_link",
                                     "wrist_1_link", "wrist_2_link", "wrist_3_link"])
    check_collisions(ur, "ur10e", [("q=0", [0.0] * 6)])

    print("== markers ==")
    check_markers(os.path.join(root, "data", "tools", "markers7.yaml"))

    if FAILURES:
        print(f"\n{len(FAILURES)} check(s) FAILED")
        return 1
    print("\nall checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
