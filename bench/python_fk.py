#!/usr/bin/python3
"""Forward kinematics from Python (issue 16): metrobot's batch call against
a vectorised NumPy peer on the same configurations, side by side.

The Panda's tool-link pose for n random configurations within the limits:
  - metrobot, one call on the (n, 7) array (chain.forward(Q));
  - metrobot, one call per configuration (the binding's per-call overhead);
  - a NumPy peer: the URDF's joints walked with batched 4 x 4 products
    (np.einsum over the n configurations), written here from the URDF.
Both answers are compared (max |difference|). Target: the batch call at
>= 100,000 configurations per second.

  /usr/bin/python3 bench/python_fk.py [--build build] [--n 200000] [--repeat 5]
Exit status 0 when the target holds and the answers agree, 1 otherwise.
"""
import argparse
import os
import sys
import time
import xml.etree.ElementTree as ET

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def rpy(r, p, y):
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return (np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]]) @ np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
            @ np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]]))


def numpy_peer(urdf, tip):
    """A vectorised FK of the chain root -> tip: returns f(Q) -> (n, 4, 4)."""
    joints = {j.find("child").get("link"): j for j in ET.parse(urdf).getroot().findall("joint")}
    chain, link = [], tip
    while link in joints:
        chain.append(joints[link])
        link = joints[link].find("parent").get("link")
    chain.reverse()
    steps = []
    for j in chain:
        o = j.find("origin")
        A = np.eye(4)
        if o is not None:
            A[:3, :3] = rpy(*[float(v) for v in o.get("rpy", "0 0 0").split()])
            A[:3, 3] = [float(v) for v in o.get("xyz", "0 0 0").split()]
        axis = None
        if j.get("type") != "fixed":
            a = np.array([float(v) for v in j.find("axis").get("xyz").split()])
            axis = a / np.linalg.norm(a)
        steps.append((A, axis))

    def forward(Q):
        n = Q.shape[0]
        T = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
        i = 0
        for A, axis in steps:
            T = T @ A
            if axis is not None:
                c, s = np.cos(Q[:, i]), np.sin(Q[:, i])
                K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
                R = np.eye(3) + s[:, None, None] * K + (1 - c)[:, None, None] * (K @ K)
                M = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
                M[:, :3, :3] = R
                T = np.einsum("nij,njk->nik", T, M)
                i += 1
        return T

    return forward


def best_of(repeat, f):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--n", type=int, default=200000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--seed", type=int, default=7)
    a = ap.parse_args()
    sys.path.insert(0, os.path.join(a.build, "python"))
    import metrobot

    urdf = os.path.join(ROOT, "data", "robots", "panda.urdf")
    chain = metrobot.RobotModel.from_urdf(urdf).chain("panda_link8")
    rng = np.random.default_rng(a.seed)
    Q = chain.lower + (chain.upper - chain.lower) * rng.random((a.n, chain.dof))
    peer = numpy_peer(urdf, "panda_link8")

    t_batch, T = best_of(a.repeat, lambda: chain.forward(Q))
    m = min(a.n, 20000)
    t_loop, _ = best_of(max(1, a.repeat // 2), lambda: [chain.forward(q) for q in Q[:m]])
    t_peer, P = best_of(a.repeat, lambda: peer(Q))
    diff = float(np.max(np.abs(T - P)))
    rate_batch, rate_loop, rate_peer = a.n / t_batch, m / t_loop, a.n / t_peer
    print(f"forward kinematics, Panda (7 joints), {a.n} configurations, seed {a.seed}, best of {a.repeat}")
    print(f"  metrobot batch call   {rate_batch:12,.0f} configurations/s  ({t_batch * 1e3:.1f} ms)")
    print(f"  metrobot per call     {rate_loop:12,.0f} configurations/s  ({m} calls)")
    print(f"  NumPy peer (batched)  {rate_peer:12,.0f} configurations/s  ({t_peer * 1e3:.1f} ms)")
    print(f"  ratio batch / peer    {rate_batch / rate_peer:.1f}x;  batch / per call {rate_batch / rate_loop:.1f}x")
    print(f"  target >= 100,000/s:  {rate_batch / 1e5:.1f}x the target;  max |metrobot - peer| {diff:.1e}")
    return 0 if rate_batch >= 1e5 and diff < 1e-9 else 1


if __name__ == "__main__":
    sys.exit(main())
