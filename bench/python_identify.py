#!/usr/bin/python3
"""Identification from Python against the CLI's (issue 16), side by side on
the same data: the Panda's 98 O1-selected configurations x 7 markers with
0.2 mm tracker noise (calibrate select + calibrate simulate).

  - CLI: `metrobot calibrate identify`'s own identification time
    (calibration.json's identification.time_s), median of --repeat runs;
  - Python: metrobot.calibration.identify(model, q, markers) timed around
    the call (the array conversion included), median of --repeat runs.
Both results are compared (max |parameter difference|). Target: Python
within 5 % of the CLI's time.

  /usr/bin/python3 bench/python_identify.py [--build build] [--repeat 7]
Exit status 0 when the target holds and the results agree, 1 otherwise.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--seed", type=int, default=7)
    a = ap.parse_args()
    sys.path.insert(0, os.path.join(a.build, "python"))
    import metrobot
    from metrobot import calibration as cal

    mb = os.path.join(a.build, "metrobot")
    urdf = os.path.join(ROOT, "data/robots/panda.urdf")
    markers_yaml = os.path.join(ROOT, "data/tools/markers7.yaml")
    work = tempfile.mkdtemp(prefix="metrobot_bench_")
    common = ["--robot", urdf, "--markers", markers_yaml]
    sel, sim = os.path.join(work, "selected.csv"), os.path.join(work, "sim")

    def quiet(cmd):
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    quiet([mb, "-q", "calibrate", "select", *common, "--tool-link", "panda_link8", "--candidates", "600",
           "--select", "98", "--seed", str(a.seed), "--output", sel])
    quiet([mb, "-q", "calibrate", "simulate", *common, "--configs-file", sel, "--seed", str(a.seed), "--output", sim])
    meas = os.path.join(sim, "calibration.csv")

    cli_t, cli_values = [], None
    for i in range(a.repeat):
        out = os.path.join(work, f"cli{i}")
        # exit 0, or 5 for a result flagged unreliable: the timing holds either way
        r = subprocess.run([mb, "-q", "calibrate", "identify", *common, "--tool-link", "panda_link8",
                            "--measurements", meas, "--output", out], stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
        if r.returncode not in (0, 5):
            sys.exit(f"calibrate identify exited {r.returncode}")
        with open(os.path.join(out, "calibration.json")) as f:
            j = json.load(f)
        cli_t.append(j["identification"]["time_s"])
        cli_values = {p["name"]: p["value"] for p in j["parameters"]}

    chain = metrobot.RobotModel.from_urdf(urdf).chain("panda_link8")
    markers = np.array(yaml.safe_load(open(markers_yaml))["markers"])
    model = cal.CalibrationModel.build(chain, markers)
    q, m = cal.read_measurements(meas, chain, len(markers))
    py_t = []
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        res = cal.identify(model, q, m)
        py_t.append(time.perf_counter() - t0)
    names = [p.name for p in model.parameters]
    diff = max(abs(res.values[names.index(n)] - v) for n, v in cli_values.items() if n in names)

    t_cli, t_py = statistics.median(cli_t), statistics.median(py_t)
    print(f"identification, Panda, {len(q)} configurations x {len(markers)} markers, seed {a.seed}, "
          f"median of {a.repeat}")
    print(f"  CLI (calibrate identify, its identification time)  {t_cli * 1e3:8.2f} ms")
    print(f"  Python (cal.identify, around the call)             {t_py * 1e3:8.2f} ms  (first call {py_t[0] * 1e3:.2f} ms;"
          " each CLI run is a first call in a new process)")
    print(f"  ratio Python / CLI {t_py / t_cli:.3f} (target <= 1.05);  max |parameter difference| {diff:.1e}")
    return 0 if t_py <= 1.05 * t_cli and diff < 1e-9 else 1


if __name__ == "__main__":
    sys.exit(main())
