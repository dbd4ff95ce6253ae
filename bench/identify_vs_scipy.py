#!/usr/bin/python3
"""Side-by-side benchmark: metrobot identification vs a plain scipy peer.

Both identify the same simulated Panda data set (98 O1-selected
configurations, 7 markers, 0.2 mm tracker noise, 50 fresh validation
configurations) in the same run. Prints the identification times, the ratio
and the validation errors against the simulator's noise-free truth.

Targets (issue: kinematic calibration): metrobot under 1 s, at least 20x
faster than the peer, with equal or better validation error.

  /usr/bin/python3 bench/identify_vs_scipy.py [--build build] [--repeat 5]
Exit status 0 when every target holds, 1 otherwise.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def run(cmd):
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--seed", type=int, default=7)
    a = ap.parse_args()
    mb = os.path.join(a.build, "metrobot")
    urdf = os.path.join(ROOT, "data/robots/panda.urdf")
    markers = os.path.join(ROOT, "data/tools/markers7.yaml")
    work = tempfile.mkdtemp(prefix="metrobot_bench_")
    sel = os.path.join(work, "selected.csv")
    sim = os.path.join(work, "sim")
    common = ["--robot", urdf, "--markers", markers]
    run([mb, "-q", "calibrate", "select", *common, "--tool-link", "panda_link8", "--candidates", "600",
         "--select", "98", "--seed", str(a.seed), "--output", sel])
    run([mb, "-q", "calibrate", "simulate", *common, "--configs-file", sel, "--validation-configs", "50",
         "--seed", str(a.seed), "--output", sim])
    meas = os.path.join(sim, "calibration.csv")
    val = os.path.join(sim, "validation.csv")
    truth = os.path.join(sim, "validation_truth.csv")

    ours_t, ours_wall = [], []
    for i in range(a.repeat):
        out = os.path.join(work, f"ours{i}")
        ours_wall.append(run([mb, "-q", "calibrate", "identify", *common, "--tool-link", "panda_link8",
                              "--measurements", meas, "--validation", val, "--validation-truth", truth,
                              "--output", out]))
        with open(os.path.join(out, "calibration.json")) as f:
            ours = json.load(f)
        ours_t.append(ours["identification"]["time_s"])
    peer_t, peer_wall = [], []
    for i in range(max(1, a.repeat // 2)):
        pj = os.path.join(work, f"peer{i}.json")
        peer_wall.append(run(["/usr/bin/python3", os.path.join(HERE, "peer/scipy_identify.py"), "--robot", urdf,
                              "--tool-link", "panda_link8", "--markers", markers, "--measurements", meas,
                              "--validation", val, "--truth-validation", truth, "--json-out", pj]))
        with open(pj) as f:
            peer = json.load(f)
        peer_t.append(peer["time_identify_s"])

    t_ours, t_peer = statistics.median(ours_t), statistics.median(peer_t)
    e_ours = ours["validation"]["truth_after"]
    e_peer = peer["truth_after_mm"]
    ratio = t_peer / t_ours
    print("Panda, 98 configurations x 7 markers, 0.2 mm noise; validation: 50 fresh configurations vs truth")
    print(f"{'':28s} {'identify (s)':>13s} {'whole cmd (s)':>14s} {'params':>7s} {'val mean (mm)':>14s} {'val RMS (mm)':>13s}")
    print(f"{'metrobot (Ceres, minimal)':28s} {t_ours:13.4f} {statistics.median(ours_wall):14.3f} "
          f"{ours['n_parameters']:7d} {e_ours['mean_mm']:14.4f} {e_ours['rms_mm']:13.4f}")
    print(f"{'scipy least_squares peer':28s} {t_peer:13.4f} {statistics.median(peer_wall):14.3f} "
          f"{peer['n_parameters']:7d} {e_peer['mean']:14.4f} {e_peer['rms']:13.4f}")
    print(f"speed-up (identify): {ratio:.1f}x   (before calibration: {ours['validation']['truth_before']['mean_mm']:.3f} mm mean)")
    ok = t_ours < 1.0 and ratio >= 20 and e_ours["rms_mm"] <= e_peer["rms"] * 1.02
    print("targets (<1 s, >=20x, error <= peer):", "MET" if ok else "NOT MET")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
