#!/usr/bin/python3
"""Make a synthetic kinematic-calibration test case from a URDF + markers file.

  /usr/bin/python3 bench/peer/make_synthetic.py --robot URDF --tool-link LINK \
      --markers YAML --out-dir DIR [--n-cal 98] [--n-val 50] [--seed 1] ...

Writes DIR/calibration.csv, DIR/validation.csv (both with tracker noise) and
DIR/validation_truth.csv (same configurations, noise-free true positions).
Format: header q1..qN,m1_x,m1_y,m1_z,...; joints in rad, positions in m in
the tracker frame; empty cell = marker not seen (only with --dropout > 0).

"True" robot = nominal URDF chain with, for every joint origin (revolute and
fixed), a random error T_origin_true = T_origin * Trans(d) * Rz Ry Rx(e)
(d ~ N(0, origin_err_mm), e ~ N(0, origin_err_mrad) per axis), plus joint
offsets q_true = q + N(0, offset_mrad) on revolute joints; markers = nominal +
N(0, marker_err_mm); tracker frame = random rotation and a translation of
random direction and length U(1, 2) m; tracker noise N(0, noise_mm) per axis.
Joint configurations are uniform within the URDF limits (continuous joints
or joints without limits: [-pi, pi]).

The forward kinematics here is a deliberately simple per-configuration 4x4
loop, independent of scipy_identify.py's vectorised one, so the two check
each other.  Optionally --truth-json writes the true parameters.
"""

import argparse
import csv
import json
import math
import os
import xml.etree.ElementTree as ET

import numpy as np
from scipy.spatial.transform import Rotation


def rpy_matrix(r, p, y):
    # URDF convention: R = Rz(y) Ry(p) Rx(r)  ==  extrinsic x-y-z
    return Rotation.from_euler("xyz", [r, p, y]).as_matrix()


def homog(R, t):
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def vec(text, default):
    return np.array([float(v) for v in text.split()]) if text else np.array(default, float)


def parse_chain(path, tool_link):
    root = ET.parse(path).getroot()
    by_child = {j.find("child").get("link"): j for j in root.findall("joint")}
    chain, link = [], tool_link
    while link in by_child:
        j = by_child[link]
        chain.append(j)
        link = j.find("parent").get("link")
    if not chain:
        raise SystemExit(f"no joints lead to '{tool_link}'")
    joints = []
    for j in reversed(chain):
        jt = j.get("type")
        if jt == "continuous":
            jt = "revolute"
        if jt not in ("revolute", "fixed"):
            raise SystemExit(f"unsupported joint type {jt}")
        o = j.find("origin")
        a = j.find("axis")
        lim = j.find("limit")
        lo, hi = -math.pi, math.pi
        if j.get("type") == "revolute" and lim is not None:
            lo = float(lim.get("lower", lo))
            hi = float(lim.get("upper", hi))
        axis = vec(a.get("xyz") if a is not None else None, [1, 0, 0])
        joints.append(
            dict(
                name=j.get("name"),
                type=jt,
                T=homog(
                    rpy_matrix(*vec(o.get("rpy") if o is not None else None, [0, 0, 0])),
                    vec(o.get("xyz") if o is not None else None, [0, 0, 0]),
                ),
                axis=axis / np.linalg.norm(axis),
                lower=lo,
                upper=hi,
            )
        )
    return joints


def parse_markers(path):
    text = open(path).read()
    try:
        import yaml

        ent = yaml.safe_load(text)["markers"]
        pts = []
        for e in ent:
            if isinstance(e, dict):
                e = e.get("position", e.get("xyz"))
            pts.append([float(v) for v in e])
    except ImportError:
        pts, inside = [], False
        for line in text.splitlines():
            s = line.split("#", 1)[0].strip()
            if s.startswith("markers:"):
                inside = True
            elif inside and s.startswith("- ["):
                pts.append([float(v) for v in s[3:].rstrip("]").split(",")])
    return np.array(pts, float)


def fk_tool(joints, origin_err, offsets, q):
    """Tool-link pose in the base frame for one configuration (4x4)."""
    T = np.eye(4)
    k = 0
    for i, j in enumerate(joints):
        T = T @ j["T"] @ origin_err[i]
        if j["type"] == "revolute":
            R = Rotation.from_rotvec(j["axis"] * (q[k] + offsets[k])).as_matrix()
            T = T @ homog(R, np.zeros(3))
            k += 1
    return T


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--robot", required=True)
    ap.add_argument("--tool-link", required=True)
    ap.add_argument("--markers", required=True)
    ap.add_argument("--out-dir", required=True)
    ap.add_argument("--n-cal", type=int, default=98)
    ap.add_argument("--n-val", type=int, default=50)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--origin-err-mm", type=float, default=1.0)
    ap.add_argument("--origin-err-mrad", type=float, default=2.0)
    ap.add_argument("--offset-mrad", type=float, default=2.0)
    ap.add_argument("--marker-err-mm", type=float, default=1.0)
    ap.add_argument("--noise-mm", type=float, default=0.2)
    ap.add_argument("--dropout", type=float, default=0.0,
                    help="probability that a marker is not seen (empty cells)")
    ap.add_argument("--truth-json", help="also write the true parameters here")
    args = ap.parse_args()

    rng = np.random.default_rng(args.seed)
    joints = parse_chain(args.robot, args.tool_link)
    markers = parse_markers(args.markers)
    rev = [j for j in joints if j["type"] == "revolute"]
    n, m = len(rev), len(markers)

    # true robot
    origin_err = []
    for _ in joints:
        d = rng.normal(0.0, args.origin_err_mm * 1e-3, 3)
        e = rng.normal(0.0, args.origin_err_mrad * 1e-3, 3)
        origin_err.append(homog(Rotation.from_euler("xyz", e).as_matrix(), d))
    offsets = rng.normal(0.0, args.offset_mrad * 1e-3, n)
    markers_true = markers + rng.normal(0.0, args.marker_err_mm * 1e-3, markers.shape)
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    T_tb = homog(Rotation.random(random_state=rng).as_matrix(),
                 direction * rng.uniform(1.0, 2.0))

    lo = np.array([j["lower"] for j in rev])
    hi = np.array([j["upper"] for j in rev])

    def sample(count):
        qs = rng.uniform(lo, hi, size=(count, n))
        truth = np.empty((count, m, 3))
        for c in range(count):
            T = T_tb @ fk_tool(joints, origin_err, offsets, qs[c])
            truth[c] = markers_true @ T[:3, :3].T + T[:3, 3]
        return qs, truth

    q_cal, y_cal = sample(args.n_cal)
    q_val, y_val = sample(args.n_val)
    noisy_cal = y_cal + rng.normal(0.0, args.noise_mm * 1e-3, y_cal.shape)
    noisy_val = y_val + rng.normal(0.0, args.noise_mm * 1e-3, y_val.shape)
    if args.dropout > 0:
        for arr in (noisy_cal, noisy_val):
            arr[rng.random(arr.shape[:2]) < args.dropout] = np.nan

    os.makedirs(args.out_dir, exist_ok=True)
    header = [f"q{i + 1}" for i in range(n)] + [
        f"m{k + 1}_{a}" for k in range(m) for a in "xyz"]

    def write(name, qs, ys):
        with open(os.path.join(args.out_dir, name), "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(header)
            for qrow, yrow in zip(qs, ys):
                cells = [repr(float(v)) for v in qrow]
                cells += ["" if math.isnan(v) else repr(float(v)) for v in yrow.reshape(-1)]
                w.writerow(cells)

    write("calibration.csv", q_cal, noisy_cal)
    write("validation.csv", q_val, noisy_val)
    write("validation_truth.csv", q_val, y_val)

    if args.truth_json:
        with open(args.truth_json, "w") as f:
            json.dump({
                "seed": args.seed,
                "tracker_T_base": T_tb.tolist(),
                "joint_names": [j["name"] for j in joints],
                "origin_error_T": [E.tolist() for E in origin_err],
                "joint_offsets": offsets.tolist(),
                "markers_true": markers_true.tolist(),
            }, f, indent=1)

    print(f"wrote {args.n_cal} calibration + {args.n_val} validation configurations "
          f"({n} joints, {m} markers) to {args.out_dir}")


if __name__ == "__main__":
    main()
