#!/usr/bin/python3
"""metrobot scan vs Open3D's Python API, side by side in the same run.

  1. point-to-plane ICP on 100k-point clouds (bunny, 0.1 mm noise, offset
     2 mm / 4.5 mrad): metrobot's scan::icp_point_to_plane (bench_scan_icp,
     one stage without kernel = the same steps as registration_icp, and
     metrobot's default two-stage + Tukey) vs o3d.pipelines.registration;
  2. the whole 10-view pipeline on the frames of `metrobot scan run
     examples/scan-bunny.yaml`: `metrobot scan reconstruct` (CLI, wall time)
     vs bench/peer/open3d_pipeline.py (same steps and parameters).

Usage: /usr/bin/python3 bench/scan_vs_open3d.py [--build build] [--frames DIR --handeye JSON]
Needs python3-open3d (Debian). Prints a table with the ratios.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import open3d as o3d

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(HERE, "peer"))
import open3d_pipeline  # noqa: E402

reg = o3d.pipelines.registration


def rot(w):
    th = np.linalg.norm(w)
    k = w / th
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


def icp_bench(build, work, repeats):
    rng = np.random.default_rng(5)
    mesh = o3d.io.read_triangle_mesh(os.path.join(ROOT, "data", "objects", "bunny.ply"))
    o3d.utility.random.seed(5)
    tgt = mesh.sample_points_uniformly(100000)
    src = mesh.sample_points_uniformly(100000)
    tgt.points = o3d.utility.Vector3dVector(np.asarray(tgt.points) + rng.normal(0, 1e-4, (100000, 3)))
    T = np.eye(4)
    T[:3, :3] = rot(np.array([0.003, -0.002, 0.0025]))
    T[:3, 3] = [0.0012, -0.0010, 0.0012]
    pts = np.asarray(src.points) + rng.normal(0, 1e-4, (100000, 3))
    src.points = o3d.utility.Vector3dVector((np.linalg.inv(T) @ np.c_[pts, np.ones(len(pts))].T).T[:, :3])
    src.normals = o3d.utility.Vector3dVector()
    tgt.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=0.002, max_nn=30))
    sp, tp = os.path.join(work, "icp_src.ply"), os.path.join(work, "icp_tgt.ply")
    o3d.io.write_point_cloud(sp, src)
    o3d.io.write_point_cloud(tp, tgt)
    crit = reg.ICPConvergenceCriteria(1e-6, 1e-6, 30)
    best = 1e30
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = reg.registration_icp(src, tgt, 0.002, np.eye(4), reg.TransformationEstimationPointToPlane(), crit)
        best = min(best, time.perf_counter() - t0)
    py = {"time_s": best, "fitness": r.fitness, "t_err_m": float(np.linalg.norm(r.transformation[:3, 3] - T[:3, 3]))}
    cpp = {}
    exe = os.path.join(build, "bench", "bench_scan_icp")
    if os.path.exists(exe):
        out = subprocess.run([exe, sp, tp, "0.002", "30", str(repeats)], check=True, capture_output=True, text=True)
        for line in out.stdout.splitlines():
            j = json.loads(line)
            j["t_err_m"] = float(np.linalg.norm(np.array(j["t"]) - T[:3, 3]))
            cpp[j["mode"]] = j
    return py, cpp


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--frames", help="frame directory (default: run `metrobot scan run examples/scan-bunny.yaml`)")
    ap.add_argument("--handeye", help="hand-eye JSON for --frames")
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    work = tempfile.mkdtemp(prefix="scan_vs_open3d_")
    metrobot = os.path.join(a.build, "metrobot")

    py, cpp = icp_bench(a.build, work, a.repeats)
    print("point-to-plane ICP, 100k-point bunny clouds (best of %d)" % a.repeats)
    print("  %-44s %10s %9s %12s" % ("", "time (s)", "fitness", "|t err| um"))
    print("  %-44s %10.3f %9.4f %12.2f" % ("Open3D Python registration_icp", py["time_s"], py["fitness"], py["t_err_m"] * 1e6))
    for mode, label in (("plain", "metrobot icp_point_to_plane (same steps)"), ("default", "metrobot default (coarse + Tukey)")):
        if mode in cpp:
            c = cpp[mode]
            print("  %-44s %10.3f %9.4f %12.2f   ratio Open3D-Python/metrobot %.2f" % (
                label, c["time_s"], c["fitness"], c["t_err_m"] * 1e6, py["time_s"] / c["time_s"]))
        else:
            print("  %-44s %10s (build target bench_scan_icp missing)" % (label, "n/a"))

    frames, handeye = a.frames, a.handeye
    if not frames:
        run_dir = os.path.join(work, "run")
        subprocess.run([metrobot, "-q", "scan", "run", os.path.join(ROOT, "examples", "scan-bunny.yaml"),
                        "--output", run_dir], check=True, stdout=subprocess.DEVNULL)
        frames = os.path.join(run_dir, "campaign", "data")
        handeye = os.path.join(run_dir, "handeye.json")
    t0 = time.perf_counter()
    subprocess.run([metrobot, "-q", "scan", "reconstruct", "--frames", frames, "--handeye", handeye,
                    "--output", os.path.join(work, "rec")], check=True, stdout=subprocess.DEVNULL)
    t_cpp = time.perf_counter() - t0
    rec_json = json.load(open(os.path.join(work, "rec", "reconstruction.json")))
    rep = rec_json["reconstruction"]
    # The peer runs with the very options metrobot used (no drift between the two).
    t_py, _ = open3d_pipeline.pipeline(frames, handeye, options=rec_json["options"])
    print("\nwhole pipeline, %d views (frames -> registration -> pose graph -> TSDF mesh)" % t_py["frames"])
    print("  %-44s %10.2f s (registration %.2f s, fusion %.2f s; %d mesh vertices)" % (
        "metrobot scan reconstruct (CLI, wall)", t_cpp, rep["registration"]["time_s"], rep["fusion"]["time_s"],
        rep["fusion"]["mesh_vertices"]))
    print("  %-44s %10.2f s (preprocess %.2f, ICP %.2f, pose graph %.2f, TSDF %.2f; %d edges, %d vertices)" % (
        "Open3D Python, same steps", t_py["total_s"], t_py["preprocess_s"], t_py["icp_s"], t_py["pose_graph_s"],
        t_py["tsdf_s"], t_py["icp_edges"], t_py["mesh_vertices"]))
    print("  ratio Open3D-Python / metrobot: %.2f" % (t_py["total_s"] / t_cpp))
    print("\n(work files in %s)" % work)


if __name__ == "__main__":
    main()
