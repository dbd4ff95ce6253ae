"""The scan reconstruction pipeline written with Open3D's Python API (the peer
of metrobot's C++ pipeline), the same steps and parameters as metrobot's
defaults (src/scan/include/metrobot/scan/{registration,fusion}.hpp):

  frames (frame_NNNNNN.json + .depth.f32, T_base_flange) -> camera clouds
  -> voxel 1 mm, statistical outliers (20, 2.0), normals (r 2 mm, 30 nn)
  -> point-to-plane ICP between pairs whose view axes differ by <= 1 rad
     (coarse stage 6 mm on a 3 mm source, fine stage 2 mm with a Tukey kernel)
  -> pose graph: node 0 = base, prior edges from the kinematic poses, ICP
     edges with information / rmse^2, LM, reference node 0
  -> ScalableTSDFVolume (0.5 mm voxel, 2 mm truncation, 8^3 blocks) -> mesh.

Usage: python3 open3d_pipeline.py FRAMES_DIR HANDEYE_JSON [OUT_MESH.ply]
Prints a JSON line with the step times.
"""
import glob
import json
import os
import sys
import time

import numpy as np
import open3d as o3d

reg = o3d.pipelines.registration


def read_frames(d):
    frames = []
    for p in sorted(glob.glob(os.path.join(d, "frame_*.json"))):
        j = json.load(open(p))
        k = j["intrinsics"]
        depth = np.fromfile(os.path.join(d, j["depth_file"]), dtype="<f4").reshape(k["height"], k["width"])
        T = np.array(j["T_base_flange"], dtype=float)
        frames.append((k, depth, T))
    return frames


def back_project(k, depth):
    v, u = np.nonzero(depth > 0)
    z = depth[v, u].astype(float)
    x = (u - k["cx"]) / k["fx"] * z
    y = (v - k["cy"]) / k["fy"] * z
    return np.stack([x, y, z], axis=1)


def preprocess(points):
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    pc = pc.voxel_down_sample(0.001)
    pc, _ = pc.remove_statistical_outlier(20, 2.0)
    pc.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=0.002, max_nn=30), fast_normal_computation=False)
    pc.orient_normals_towards_camera_location(np.zeros(3))
    return pc


def icp(src, tgt, init):
    crit = reg.ICPConvergenceCriteria(1e-6, 1e-9, 30)
    coarse = reg.registration_icp(src.voxel_down_sample(0.003), tgt, 0.006, init,
                                  reg.TransformationEstimationPointToPlane(), crit)
    T = coarse.transformation if coarse.fitness > 0 else init
    est = reg.TransformationEstimationPointToPlane(reg.TukeyLoss(k=0.0006))
    fine = reg.registration_icp(src, tgt, 0.002, T, est, crit)
    info = reg.get_information_matrix_from_point_clouds(src, tgt, 0.002, fine.transformation)
    return fine, info


def pipeline(frames_dir, handeye_json, out_mesh=None):
    t = {}
    t0 = time.perf_counter()
    X = np.array(json.load(open(handeye_json))["T_flange_camera"], dtype=float)
    frames = read_frames(frames_dir)
    priors = [T @ X for (_, _, T) in frames]
    t["read_s"] = time.perf_counter() - t0
    t1 = time.perf_counter()
    clouds = [preprocess(back_project(k, d)) for (k, d, _) in frames]
    t["preprocess_s"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    n = len(frames)
    sig_t, sig_r = 0.002, 0.0045
    prior_info = np.diag([1 / sig_r**2] * 3 + [1 / sig_t**2] * 3)
    g = reg.PoseGraph()
    g.nodes.append(reg.PoseGraphNode(np.eye(4)))
    for P in priors:
        g.nodes.append(reg.PoseGraphNode(P))
    for k, P in enumerate(priors):
        g.edges.append(reg.PoseGraphEdge(k + 1, 0, P, prior_info, uncertain=False))
    edges = 0
    for i in range(n):
        for j in range(i + 1, n):
            if priors[i][:3, 2] @ priors[j][:3, 2] < np.cos(1.0):
                continue
            init = np.linalg.inv(priors[i]) @ priors[j]
            r, info = icp(clouds[j], clouds[i], init)
            if r.fitness < 0.3:
                continue
            rmse = max(r.inlier_rmse, 1e-4)
            g.edges.append(reg.PoseGraphEdge(j + 1, i + 1, r.transformation, info / rmse**2, uncertain=False))
            edges += 1
    t["icp_s"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    crit = reg.GlobalOptimizationConvergenceCriteria()
    crit.max_iteration = 100
    opt = reg.GlobalOptimizationOption(max_correspondence_distance=0.002, edge_prune_threshold=0.25,
                                       preference_loop_closure=1.0, reference_node=0)
    reg.global_optimization(g, reg.GlobalOptimizationLevenbergMarquardt(), crit, opt)
    poses = [np.linalg.inv(g.nodes[0].pose) @ g.nodes[k + 1].pose for k in range(n)]
    t["pose_graph_s"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    vol = o3d.pipelines.integration.ScalableTSDFVolume(
        voxel_length=0.0005, sdf_trunc=0.002, color_type=o3d.pipelines.integration.TSDFVolumeColorType.NoColor,
        volume_unit_resolution=8, depth_sampling_stride=4)
    for (k, d, _), T in zip(frames, poses):
        intr = o3d.camera.PinholeCameraIntrinsic(k["width"], k["height"], k["fx"], k["fy"], k["cx"], k["cy"])
        depth = o3d.geometry.Image(np.ascontiguousarray(d.astype(np.float32)))
        color = o3d.geometry.Image(np.zeros((k["height"], k["width"]), dtype=np.float32))
        rgbd = o3d.geometry.RGBDImage()
        rgbd.depth = depth
        rgbd.color = color
        vol.integrate(rgbd, intr, np.linalg.inv(T))
    mesh = vol.extract_triangle_mesh()
    mesh.compute_vertex_normals()
    t["tsdf_s"] = time.perf_counter() - t1
    if out_mesh:
        o3d.io.write_triangle_mesh(out_mesh, mesh)
    t["total_s"] = time.perf_counter() - t0
    t["frames"] = n
    t["icp_edges"] = edges
    t["mesh_vertices"] = len(mesh.vertices)
    return t, poses


if __name__ == "__main__":
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    res, _ = pipeline(sys.argv[1], sys.argv[2], sys.argv[3] if len(sys.argv) > 3 else None)
    print(json.dumps(res))
