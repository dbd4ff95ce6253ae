#!/usr/bin/python3
"""Plain scipy peer for benchmarking metrobot's kinematic identification.

This is the kind of calibration script a typical lab would write with
numpy + scipy: a non-minimal ("every joint origin gets 6 error parameters plus
a joint offset") model, residuals = predicted minus measured marker positions,
solved with scipy.optimize.least_squares (TRF, finite-difference Jacobian).
It is meant to be an honest, reasonably efficient baseline (the forward
kinematics is vectorised over all configurations), not a strawman.

Run with Debian's interpreter (it has numpy and scipy):

  /usr/bin/python3 bench/peer/scipy_identify.py --robot URDF --tool-link LINK \
      --markers YAML --measurements CSV [--validation CSV] \
      [--truth-validation CSV] --json-out FILE

Model
  world (tracker) <- base : 6 unknowns (translation, rotation vector)
  for every revolute joint i of the root->tool chain:
      T_i = T_{i-1} * Origin_i * Pert_i * Rot(axis_i, q_i + offset_i)
      Pert_i = [Rodrigues(drx,dry,drz) | (dx,dy,dz)]   -> 6 + 1 unknowns
  fixed joints: nominal origin, no unknowns (absorbed by the markers)
  markers: 3 unknowns each, in the tool-link frame.
The set is redundant (e.g. the base absorbs joint 1's origin error, offsets
and rotations about the joint axis overlap).  TRF copes with the rank
deficiency, but we add a tiny Tikhonov term (weight 1e-6, residual units m
against m / rad) on the joint perturbations and offsets so that the null space
is pinned to the minimum-norm perturbation and the problem is well posed.

Validation errors are Euclidean distances per observed (configuration,
marker) pair, reported as mean / RMS / max in mm.
"""

import argparse
import csv
import json
import math
import sys
import time
import xml.etree.ElementTree as ET

import numpy as np
from scipy.optimize import least_squares

TIKHONOV_WEIGHT = 1e-6


# --------------------------------------------------------------------------
# small rotation helpers
# --------------------------------------------------------------------------
def rpy_to_matrix(r, p, y):
    """URDF convention: R = Rz(y) * Ry(p) * Rx(r)."""
    cr, sr = math.cos(r), math.sin(r)
    cp, sp = math.cos(p), math.sin(p)
    cy, sy = math.cos(y), math.sin(y)
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return rz @ ry @ rx


def skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def rotvec_to_matrix(rv):
    th2 = float(rv[0] * rv[0] + rv[1] * rv[1] + rv[2] * rv[2])
    k = skew(rv)
    if th2 < 1e-8:
        # Taylor series for small angles (avoids cancellation in 1 - cos)
        a, b = 1.0 - th2 / 6.0, 0.5 - th2 / 24.0
    else:
        th = math.sqrt(th2)
        a, b = math.sin(th) / th, (1.0 - math.cos(th)) / th2
    return np.eye(3) + a * k + b * (k @ k)


def matrix_to_rotvec(r):
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(r).as_rotvec()


# --------------------------------------------------------------------------
# input parsing
# --------------------------------------------------------------------------
def _floats(text, default):
    if text is None:
        return np.array(default, dtype=float)
    return np.array([float(v) for v in text.split()], dtype=float)


def parse_urdf_chain(path, tool_link):
    """Return the list of joints from the root link to tool_link.

    Each joint is a dict {name, type ('revolute'|'fixed'), R (3x3), t (3,),
    axis (3,), lower, upper}.  Continuous joints are treated as revolute.
    """
    root = ET.parse(path).getroot()
    by_child = {}
    for j in root.findall("joint"):
        child = j.find("child").get("link")
        by_child[child] = j
    links = {l.get("name") for l in root.findall("link")}
    if tool_link not in links and tool_link not in by_child:
        raise SystemExit(f"tool link '{tool_link}' not found in {path}")
    chain = []
    link = tool_link
    seen = set()
    while link in by_child:
        if link in seen:
            raise SystemExit("kinematic loop in URDF")
        seen.add(link)
        j = by_child[link]
        chain.append(j)
        link = j.find("parent").get("link")
    chain.reverse()
    joints = []
    for j in chain:
        jtype = j.get("type")
        if jtype == "continuous":
            jtype = "revolute"
        if jtype not in ("revolute", "fixed"):
            raise SystemExit(f"joint '{j.get('name')}' has unsupported type '{jtype}'")
        org = j.find("origin")
        xyz = _floats(org.get("xyz") if org is not None else None, [0, 0, 0])
        rpy = _floats(org.get("rpy") if org is not None else None, [0, 0, 0])
        ax_el = j.find("axis")
        axis = _floats(ax_el.get("xyz") if ax_el is not None else None, [1, 0, 0])
        lim = j.find("limit")
        lower = float(lim.get("lower", -math.pi)) if lim is not None else -math.pi
        upper = float(lim.get("upper", math.pi)) if lim is not None else math.pi
        joints.append(
            dict(
                name=j.get("name"),
                type=jtype,
                R=rpy_to_matrix(*rpy),
                t=xyz,
                axis=axis / np.linalg.norm(axis),
                lower=lower,
                upper=upper,
            )
        )
    return joints


def _marker_entry(e):
    if isinstance(e, dict):
        for key in ("position", "xyz", "p", "pos"):
            if key in e:
                return [float(v) for v in e[key]]
        if all(k in e for k in ("x", "y", "z")):
            return [float(e["x"]), float(e["y"]), float(e["z"])]
        raise SystemExit(f"cannot read marker entry {e!r}")
    return [float(v) for v in e]


def parse_markers(path):
    """Markers YAML: `markers:` holding a list of [x, y, z] (metres)."""
    text = open(path).read()
    try:
        import yaml  # PyYAML, if this interpreter happens to have it

        doc = yaml.safe_load(text)
        entries = doc["markers"]
        pts = [_marker_entry(e) for e in entries]
    except ImportError:
        # minimal fallback: flow-style "- [x, y, z]" lines after "markers:"
        pts = []
        inside = False
        for line in text.splitlines():
            s = line.split("#", 1)[0].rstrip()
            if not s.strip():
                continue
            if s.strip().startswith("markers:"):
                inside = True
                rest = s.split(":", 1)[1].strip()
                if rest.startswith("[["):
                    inner = rest[1:-1]
                    for part in inner.split("]"):
                        part = part.strip(" ,[")
                        if part:
                            pts.append([float(v) for v in part.split(",")])
                    inside = False
                continue
            if inside:
                if not s.startswith((" ", "\t", "-")):
                    inside = False
                    continue
                s = s.strip()
                if s.startswith("- ["):
                    pts.append([float(v) for v in s[3:].rstrip("]").split(",")])
    pts = np.array(pts, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) == 0:
        raise SystemExit(f"could not read markers from {path}")
    return pts


def parse_measurements(path, n_joints, n_markers):
    """Return q (N, n_joints), y (N, M, 3) with NaN for unseen markers."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = [h.strip() for h in rows[0]]
    col = {h: i for i, h in enumerate(header)}
    qcols = [col[f"q{i + 1}"] for i in range(n_joints)]
    mcols = [[col[f"m{m + 1}_{a}"] for a in "xyz"] for m in range(n_markers)]
    extra_q = [h for h in header if h.startswith("q") and h[1:].isdigit() and int(h[1:]) > n_joints]
    if extra_q:
        raise SystemExit(f"{path}: has more joint columns than the chain's {n_joints} revolute joints")

    def val(s):
        s = s.strip()
        if s == "" or s.lower() == "nan":
            return math.nan
        return float(s)

    data = [[val(c) for c in r] for r in rows[1:] if r and any(c.strip() for c in r)]
    data = np.array(data, dtype=float)
    q = data[:, qcols]
    y = data[:, np.array(mcols).reshape(-1)].reshape(len(data), n_markers, 3)
    # a marker is either seen (all 3 coordinates) or not
    unseen = np.isnan(y).any(axis=2)
    y[unseen] = np.nan
    return q, y


# --------------------------------------------------------------------------
# model
# --------------------------------------------------------------------------
class ChainModel:
    """Vectorised forward kinematics of the perturbed chain."""

    def __init__(self, joints, n_markers):
        self.joints = joints
        self.rev = [i for i, j in enumerate(joints) if j["type"] == "revolute"]
        self.n_rev = len(self.rev)
        self.n_markers = n_markers
        self.n_params = 6 + 7 * self.n_rev + 3 * n_markers
        self.i_joint = 6
        self.i_marker = 6 + 7 * self.n_rev
        # skew matrices of the axes and their squares, for batched Rodrigues
        self.K = {i: skew(joints[i]["axis"]) for i in self.rev}
        self.K2 = {i: self.K[i] @ self.K[i] for i in self.rev}

    def split(self, x):
        base = x[:6]
        jp = x[self.i_joint : self.i_marker].reshape(self.n_rev, 7)
        mk = x[self.i_marker :].reshape(self.n_markers, 3)
        return base, jp, mk

    def markers_in_base(self, x, q, markers=None):
        """Marker positions in the robot base frame, (N, M, 3)."""
        _, jp, mk = self.split(x)
        if markers is not None:
            mk = markers
        n = q.shape[0]
        R = np.broadcast_to(np.eye(3), (n, 3, 3))
        p = np.zeros((n, 3))
        k = 0
        for i, j in enumerate(self.joints):
            if j["type"] == "fixed":
                p = p + R @ j["t"]
                R = R @ j["R"]
                continue
            d = jp[k, 0:3]
            dr = jp[k, 3:6]
            off = jp[k, 6]
            Ro = j["R"] @ rotvec_to_matrix(dr)
            to = j["t"] + j["R"] @ d
            p = p + R @ to
            R = R @ Ro
            th = q[:, k] + off
            s = np.sin(th)[:, None, None]
            c1 = (1.0 - np.cos(th))[:, None, None]
            Rq = np.eye(3) + s * self.K[i] + c1 * self.K2[i]
            R = R @ Rq
            k += 1
        return p[:, None, :] + np.einsum("nij,mj->nmi", R, mk)

    def predict(self, x, q, markers=None):
        Rb = rotvec_to_matrix(x[3:6])
        pb = self.markers_in_base(x, q, markers)
        return pb @ Rb.T + x[0:3]


def kabsch(a, b):
    """R, t minimising sum |R a + t - b|^2 (rows are points)."""
    ca, cb = a.mean(axis=0), b.mean(axis=0)
    h = (a - ca).T @ (b - cb)
    u, _, vt = np.linalg.svd(h)
    dfix = np.diag([1.0, 1.0, np.sign(np.linalg.det(vt.T @ u.T))])
    r = vt.T @ dfix @ u.T
    return r, cb - r @ ca


def error_stats_mm(pred, meas):
    seen = ~np.isnan(meas).any(axis=2)
    e = np.linalg.norm(pred - meas, axis=2)[seen] * 1e3
    return {
        "mean": float(e.mean()),
        "rms": float(math.sqrt(np.mean(e * e))),
        "max": float(e.max()),
        "n": int(e.size),
    }


# --------------------------------------------------------------------------
def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robot", required=True)
    ap.add_argument("--tool-link", required=True)
    ap.add_argument("--markers", required=True)
    ap.add_argument("--measurements", required=True)
    ap.add_argument("--validation")
    ap.add_argument("--truth-validation")
    ap.add_argument("--json-out", required=True)
    ap.add_argument("--max-nfev", type=int, default=200)
    ap.add_argument("--tol", type=float, default=1e-10, help="ftol = xtol = gtol")
    ap.add_argument("--tikhonov", type=float, default=TIKHONOV_WEIGHT,
                    help="weight of the null-space-pinning term (default %(default)g)")
    args = ap.parse_args(argv)

    # ---- file parsing (not timed) ----
    joints = parse_urdf_chain(args.robot, args.tool_link)
    markers_nom = parse_markers(args.markers)
    model = ChainModel(joints, len(markers_nom))
    q, y = parse_measurements(args.measurements, model.n_rev, len(markers_nom))
    val = tru = None
    if args.validation:
        val = parse_measurements(args.validation, model.n_rev, len(markers_nom))
    if args.truth_validation:
        tru = parse_measurements(args.truth_validation, model.n_rev, len(markers_nom))

    # ---- identification (timed: set-up + least_squares) ----
    t0 = time.perf_counter()
    seen = ~np.isnan(y).any(axis=2)  # (N, M)
    y_obs = y[seen]  # (K, 3)
    n_obs = y_obs.shape[0]

    x0 = np.zeros(model.n_params)
    x0[model.i_marker :] = markers_nom.reshape(-1)
    # initial tracker<-base from a rigid point-set fit of the nominal model
    pb0 = model.markers_in_base(x0, q)[seen]
    Rb0, tb0 = kabsch(pb0, y_obs)
    x0[0:3] = tb0
    x0[3:6] = matrix_to_rotvec(Rb0)

    reg = slice(model.i_joint, model.i_marker)
    calls = [0]

    def residuals(x):
        calls[0] += 1
        r = (model.predict(x, q)[seen] - y_obs).reshape(-1)
        # Tikhonov term on the joint perturbations/offsets: pins the null space
        return np.concatenate([r, args.tikhonov * x[reg]])

    sol = least_squares(
        residuals,
        x0,
        method="trf",
        jac="2-point",
        x_scale="jac",
        ftol=args.tol,
        xtol=args.tol,
        gtol=args.tol,
        max_nfev=args.max_nfev,
    )
    t_identify = time.perf_counter() - t0

    x = sol.x
    r_fit = residuals(x)[: 3 * n_obs].reshape(-1, 3)
    fit_rms_mm = float(math.sqrt(np.mean(np.sum(r_fit ** 2, axis=1)))) * 1e3

    out = {
        "tool": "scipy_identify.py",
        "time_identify_s": t_identify,
        "n_parameters": int(model.n_params),
        "n_residuals": int(3 * n_obs),
        "n_configurations": int(q.shape[0]),
        "nfev": int(sol.nfev),
        "njev": int(sol.njev) if sol.njev is not None else None,
        "n_residual_calls_total": int(calls[0] - 1),
        "status": int(sol.status),
        "message": sol.message,
        "calibration_rms_mm": fit_rms_mm,
        "tikhonov_weight": args.tikhonov,
        "max_abs_joint_perturbation": float(np.abs(x[reg]).max()),
    }

    # nominal model: identified-free, initial rigid fit, nominal markers
    x_nom = x0.copy()
    if val is not None:
        qv, yv = val
        out["validation_before_mm"] = error_stats_mm(model.predict(x_nom, qv), yv)
        out["validation_after_mm"] = error_stats_mm(model.predict(x, qv), yv)
    if tru is not None:
        qt, yt = tru
        out["truth_before_mm"] = error_stats_mm(model.predict(x_nom, qt), yt)
        out["truth_after_mm"] = error_stats_mm(model.predict(x, qt), yt)

    with open(args.json_out, "w") as f:
        json.dump(out, f, indent=2)
        f.write("\n")

    line = (
        f"scipy peer: {model.n_params} params, {3 * n_obs} residuals, "
        f"nfev={sol.nfev} njev={out['njev']} calls={out['n_residual_calls_total']}, "
        f"t={t_identify:.3f} s, fit rms {fit_rms_mm:.4f} mm"
    )
    if val is not None:
        line += (
            f", validation rms {out['validation_before_mm']['rms']:.3f} -> "
            f"{out['validation_after_mm']['rms']:.4f} mm"
        )
    if tru is not None:
        line += (
            f", truth rms {out['truth_before_mm']['rms']:.3f} -> "
            f"{out['truth_after_mm']['rms']:.4f} mm"
        )
    print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
