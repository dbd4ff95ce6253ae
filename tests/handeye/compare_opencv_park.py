#!/usr/bin/python3
"""CTest: metrobot's hand-eye median error is below OpenCV Park's on the same trials.

  /usr/bin/python3 compare_opencv_park.py METROBOT_BINARY

`metrobot handeye simulate --trials 100 --evaluate` writes the issue's 100
seeded trials (24 half-sphere poses, camera noise 2 mrad / 1 mm, robot noise
0.5 mrad / 0.1 mm per axis) and our per-trial true errors; Debian's OpenCV
(cv2.calibrateHandEye, CALIB_HAND_EYE_PARK) solves the same CSV files. Exit 0
when our refined median translation and rotation errors are both below
OpenCV Park's.
"""
import json
import os
import subprocess
import sys
import tempfile

import cv2
import numpy as np


def quat_to_matrix(qx, qy, qz, qw):
    n = np.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    x, y, z, w = qx / n, qy / n, qz / n, qw / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def load_poses(path):
    with open(path) as f:
        header = f.readline().strip()
        assert header == "x,y,z,qx,qy,qz,qw", header
        rows = [list(map(float, line.split(","))) for line in f if line.strip()]
    return [quat_to_matrix(*r[3:]) for r in rows], [np.array(r[:3]) for r in rows]


def angle(R):
    return float(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1)))


def main():
    binary = sys.argv[1]
    with tempfile.TemporaryDirectory(prefix="metrobot_he_cv_") as tmp:
        subprocess.run([binary, "--quiet", "handeye", "simulate", "--trials", "100", "--evaluate", "--seed", "1",
                        "--output", tmp], check=True, stdout=subprocess.DEVNULL)
        ev = json.load(open(os.path.join(tmp, "evaluation.json")))
        ours_t, ours_r, cv_t, cv_r = [], [], [], []
        for r in ev["results"]:
            d = os.path.join(tmp, "trial_%03d" % r["trial"])
            truth = np.array(json.load(open(os.path.join(d, "truth.json")))["T_flange_camera"])
            Rg, tg = load_poses(os.path.join(d, "robot_poses.csv"))
            Rc, tc = load_poses(os.path.join(d, "camera_poses.csv"))
            R, t = cv2.calibrateHandEye(Rg, tg, Rc, tc, method=cv2.CALIB_HAND_EYE_PARK)
            cv_t.append(np.linalg.norm(t.ravel() - truth[:3, 3]))
            cv_r.append(angle(R.T @ truth[:3, :3]))
            ours_t.append(r["refined"]["X"]["translation_m"])
            ours_r.append(r["refined"]["X"]["rotation_rad"])
    mt, mr, ct, cr = (1e3 * np.median(v) for v in (ours_t, ours_r, cv_t, cv_r))
    print("100 trials, median error of T_flange_camera:")
    print("  metrobot refined : %.4f mm  %.4f mrad  (max %.3f mm)" % (mt, mr, 1e3 * max(ours_t)))
    print("  OpenCV %s Park : %.4f mm  %.4f mrad  (max %.3f mm)" % (cv2.__version__, ct, cr, 1e3 * max(cv_t)))
    ok = mt < ct and mr < cr
    print("PASS" if ok else "FAIL: metrobot's median is not below OpenCV Park's")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
