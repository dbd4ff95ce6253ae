"""The scan reconstruction pipeline written with Open3D's Python API (the peer
of metrobot's C++ pipeline), the same steps with the same parameters: the
"options" that `metrobot scan reconstruct` writes to reconstruction.json
(OPTIONS_JSON), or metrobot's defaults without it:

  frames (frame_NNNNNN.json + .depth.f32, T_base_flange) -> camera clouds
  -> voxel (0.5 mm), statistical outliers (20, 2.0), normals (r 2 mm, 30 nn)
  -> point-to-plane ICP between pairs whose view axes differ by <= 1 rad
     (coarse stage 3x the distance on a 1.5x-distance source, fine stage 2 mm
     with a Tukey kernel), edges rejected below the minimum fitness or when
     the correction exceeds the prior sigmas
  -> pose graph: node 0 = base, prior edges from the kinematic poses, ICP
     edges with information / rmse^2, LM, reference node 0
  -> ScalableTSDFVolume (0.5 mm voxel, 2 mm truncation, 8^3 blocks) -> mesh.

Usage: python3 open3d_pipeline.py FRAMES_DIR HANDEYE_JSON [OUT_MESH.ply] [OPTIONS_JSON]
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


# metrobot's defaults (reconstruction.json "options" has the same shape).
DEFAULTS = {
    "registration": {
        "preprocess": {"voxel_m": 0.0005, "outlier_neighbours": 20, "outlier_std_ratio": 2.0,
                       "normal_radius_m": 0.002, "normal_max_neighbours": 30},
        "icp": {"max_correspondence_m": 0.002, "coarse_factor": 3.0, "tukey_k_m": 0.0006, "max_iterations": 30},
        "max_view_angle_rad": 1.0, "min_fitness": 0.3, "max_correction_sigmas": 6.0,
        "prior_sigma_translation_m": 0.002, "prior_sigma_rotation_rad": 0.0045,
    },
    "fusion": {"voxel_m": 0.0005, "truncation_m": 0.002, "volume_unit_resolution": 8},
}


def preprocess(points, o):
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    if o["voxel_m"] > 0:
        pc = pc.voxel_down_sample(o["voxel_m"])
    if o["outlier_neighbours"] > 0:
        pc, _ = pc.remove_statistical_outlier(o["outlier_neighbours"], o["outlier_std_ratio"])
    pc.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=o["normal_radius_m"],
                                                             max_nn=o["normal_max_neighbours"]),
                        fast_normal_computation=False)
    pc.orient_normals_towards_camera_location(np.zeros(3))
    return pc


def icp(src, tgt, init, o):
    crit = reg.ICPConvergenceCriteria(1e-6, 1e-9, o["max_iterations"])
    d = o["max_correspondence_m"]
    T = init
    if o["coarse_factor"] > 1:
        dc = d * o["coarse_factor"]
        coarse = reg.registration_icp(src.voxel_down_sample(dc / 2), tgt, dc, init,
                                      reg.TransformationEstimationPointToPlane(), crit)
        T = coarse.transformation if coarse.fitness > 0 else init
    kernel = reg.TukeyLoss(k=o["tukey_k_m"]) if o["tukey_k_m"] > 0 else reg.L2Loss()
    fine = reg.registration_icp(src, tgt, d, T, reg.TransformationEstimationPointToPlane(kernel), crit)
    info = reg.get_information_matrix_from_point_clouds(src, tgt, d, fine.transformation)
    return fine, info


def rotation_angle(R):
    return float(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1)))


def pipeline(frames_dir, handeye_json, out_mesh=None, options=None):
    opt = options or DEFAULTS
    ro, fo = opt["registration"], opt["fusion"]
    t = {}
    t0 = time.perf_counter()
    X = np.array(json.load(open(handeye_json))["T_flange_camera"], dtype=float)
    frames = read_frames(frames_dir)
    priors = [T @ X for (_, _, T) in frames]
    t["read_s"] = time.perf_counter() - t0
    t1 = time.perf_counter()
    clouds = [preprocess(back_project(k, d), ro["preprocess"]) for (k, d, _) in frames]
    t["preprocess_s"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    n = len(frames)
    sig_t, sig_r = ro["prior_sigma_translation_m"], ro["prior_sigma_rotation_rad"]
    kmax = ro["max_correction_sigmas"] * np.sqrt(2.0)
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
            if priors[i][:3, 2] @ priors[j][:3, 2] < np.cos(ro["max_view_angle_rad"]):
                continue
            init = np.linalg.inv(priors[i]) @ priors[j]
            r, info = icp(clouds[j], clouds[i], init, ro["icp"])
            if r.fitness < ro["min_fitness"]:
                continue
            D = r.transformation @ np.linalg.inv(init)
            if np.linalg.norm(D[:3, 3]) > kmax * sig_t or rotation_angle(D[:3, :3]) > kmax * sig_r:
                continue
            rmse = max(r.inlier_rmse, 1e-4)
            g.edges.append(reg.PoseGraphEdge(j + 1, i + 1, r.transformation, info / rmse**2, uncertain=False))
            edges += 1
    t["icp_s"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    crit = reg.GlobalOptimizationConvergenceCriteria()
    crit.max_iteration = 100
    gopt = reg.GlobalOptimizationOption(max_correspondence_distance=ro["icp"]["max_correspondence_m"],
                                        edge_prune_threshold=0.25, preference_loop_closure=1.0, reference_node=0)
    reg.global_optimization(g, reg.GlobalOptimizationLevenbergMarquardt(), crit, gopt)
    poses = [np.linalg.inv(g.nodes[0].pose) @ g.nodes[k + 1].pose for k in range(n)]
    t["pose_graph_s"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    vol = o3d.pipelines.integration.ScalableTSDFVolume(
        voxel_length=fo["voxel_m"], sdf_trunc=fo["truncation_m"],
        color_type=o3d.pipelines.integration.TSDFVolumeColorType.NoColor,
        volume_unit_resolution=fo["volume_unit_resolution"], depth_sampling_stride=4)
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
    options = json.load(open(sys.argv[4]))["options"] if len(sys.argv) > 4 else None
    res, _ = pipeline(sys.argv[1], sys.argv[2], sys.argv[3] if len(sys.argv) > 3 else None, options)
    print(json.dumps(res))
