#!/usr/bin/env bash
# Data from bench/peer/make_synthetic.py (independent Python FK and error
# model: 1 mm / 2 mrad origin errors on every joint, 2 mrad offsets, 1 mm
# marker errors, 0.2 mm noise), identified by metrobot; the validation error
# against the generator's noise-free truth must be below 0.1 mm (and the
# nominal model's several mm).
set -euo pipefail
src=$1; bin=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for robot in panda:panda_link8 ur10e:tool0; do
  name=${robot%%:*}; tip=${robot##*:}
  /usr/bin/python3 "$src/bench/peer/make_synthetic.py" --robot "$src/data/robots/$name.urdf" --tool-link "$tip" \
    --markers "$src/data/tools/markers7.yaml" --out-dir "$tmp/$name" --n-cal 100 --n-val 40 --seed 11 > /dev/null
  "$bin" -q calibrate identify --robot "$src/data/robots/$name.urdf" --tool-link "$tip" \
    --markers "$src/data/tools/markers7.yaml" --measurements "$tmp/$name/calibration.csv" \
    --validation "$tmp/$name/validation.csv" --validation-truth "$tmp/$name/validation_truth.csv" \
    --output "$tmp/$name/cal" > /dev/null
  /usr/bin/python3 - "$tmp/$name/cal/calibration.json" "$name" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
b = j["validation"]["truth_before"]["mean_mm"]; a = j["validation"]["truth_after"]["mean_mm"]
print(f"{sys.argv[2]}: {j['n_parameters']} parameters, validation mean error vs truth {b:.3f} -> {a:.4f} mm")
assert j["n_parameters"] == {"panda": 49, "ur10e": 45}[sys.argv[2]]
assert b > 1.0 and a < 0.1, (b, a)
PY
done
