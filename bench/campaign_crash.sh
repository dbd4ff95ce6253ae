#!/usr/bin/env bash
# Larger crash run of the durable campaign journal: a simulated campaign is
# started, killed with SIGKILL at random moments, resumed, killed again...
# until KILLS kills have been made, then resumed to the end and checked:
# every waypoint measured exactly once, every data file's SHA-256 equal to the
# journal's, no temp/partial file in data/, `campaign status --json` consistent.
#
# Then, on the 361-pose example (examples/campaign-sphere.yaml), the time
# from `campaign resume` to the robot's first motion (the first `planned`
# event after `resumed`): the plan is stored, so resume does not plan again.
# KILLS=0 runs only this part.
#
#   bash bench/campaign_crash.sh [BINARY=build/metrobot] [KILLS=300] [WAYPOINTS=60] [SEED=1]
set -euo pipefail
BIN=${1:-build/metrobot}
KILLS=${2:-300}
N=${3:-60}
SEED=${4:-1}
[ -x "$BIN" ] || { echo "no binary at $BIN (build first)" >&2; exit 2; }
BIN=$(cd "$(dirname "$BIN")" && pwd)/$(basename "$BIN")
WORK=$(mktemp -d /tmp/metrobot-crash-bench-XXXXXX)
trap 'rm -rf "$WORK"' EXIT
CFG=$WORK/campaign.yaml
DIR=$WORK/journal

/usr/bin/python3 - "$CFG" "$N" <<'PY'
import math, sys
path, n = sys.argv[1], int(sys.argv[2])
rows = []
for i in range(n):
    t = i / max(n - 1, 1)
    rows.append([-1.4 + 2.8 * t, 0.3 if i % 2 else -0.2, 0.2 * math.sin(6 * t), -2.1 + 0.6 * t,
                 0.3 * math.cos(3 * t), 1.7, 0.785])
    if i == n // 3:
        rows.append([0.0, 0.0, 0.0, 0.5, 0.0, 1.0, 0.0])  # q4 above its limit: skipped
with open(path, "w") as f:
    f.write("campaign: {id: crash-bench}\nrobot: {urdf: panda, tool_link: panda_link8}\n")
    f.write("trajectory:\n  type: joints\n  waypoints:\n")
    for r in rows:
        f.write("    - [" + ", ".join(f"{x:.5f}" for x in r) + "]\n")
    f.write("execution: {velocity_scaling: 0.5, acceleration_scaling: 0.5, move_retries: 3, measure_retries: 3}\n")
    f.write("driver: {type: simulated, time_scale: 0.02, protective_stop_probability: 0.1, seed: 3}\n")
    f.write("device: {type: simulated, settle_time_s: 0.2, measure_time_s: 0.5, failure_probability: 0.1, seed: 4}\n")
PY

cat > "$WORK/verify.py" <<'PY'
# Checks one finished campaign journal; prints one line; exits non-zero on failure.
import hashlib, json, os, subprocess, sys, collections
d, binary = sys.argv[1], sys.argv[2]
camp = json.load(open(os.path.join(d, "campaign.json")))
ids = [w["id"] for w in camp["definition"]["waypoints"]]
reachable = {w["id"] for w in camp["definition"]["waypoints"] if w["reachable"]}
events = [json.loads(l) for l in open(os.path.join(d, "journal.jsonl"))]
assert [e["seq"] for e in events] == list(range(1, len(events) + 1)), "sequence gap"
measured = collections.Counter(e["waypoint"] for e in events if e["type"] == "measured")
reached = collections.Counter(e["waypoint"] for e in events if e["type"] == "reached")
runs = [e for e in events if e["type"] in ("started", "resumed")]
files = {f["path"]: f["sha256"] for e in events if e["type"] == "measured" for f in e["payload"]["files"]}
bad = [w for w in reachable if measured[w] != 1]
assert not bad, f"waypoints not measured exactly once: {bad}"
for p, h in files.items():
    assert hashlib.sha256(open(os.path.join(d, p), "rb").read()).hexdigest() == h, f"checksum mismatch {p}"
names = sorted(os.listdir(os.path.join(d, "data")))
temps = [n for n in names if ".tmp" in n or n.startswith(".")]
assert not temps, f"temp files left: {temps}"
assert {"data/" + n for n in names} == set(files), "data/ and journal disagree"
st = json.loads(subprocess.check_output([binary, "campaign", "status", "--journal", d, "--json"]))
assert st["total"] == len(ids) and not st["pending"] and not st["failed"]
assert {m["waypoint"] for m in st["measured"]} == reachable
print(len(ids), len(reachable), len(events), len(runs), sum(1 for c in reached.values() if c > 1),
      sum(1 for r in runs if r["payload"]["recovered_bytes"] > 0), sum(r["payload"]["removed_temp_files"] for r in runs))
PY

SRC=$(cd "$(dirname "$0")/.." && pwd)
RANDOM=$SEED
kills=0; procs=0; campaigns=0; start=$(date +%s.%N)
tot_wp=0; tot_events=0; tot_runs=0; tot_rem=0; tot_torn=0; tot_tmp=0
while [ "$kills" -lt "$KILLS" ]; do
  campaigns=$((campaigns + 1)); rm -rf "$DIR"; here=0
  while :; do
    if [ -f "$DIR/campaign.json" ]; then args=(-q campaign resume --journal "$DIR"); else args=(-q campaign run "$CFG" --journal "$DIR"); fi
    procs=$((procs + 1))
    rc=0
    if [ "$kills" -lt "$KILLS" ]; then
      "$BIN" "${args[@]}" >/dev/null 2>"$WORK/err" &
      pid=$!
      sleep "0.$(printf "%03d" $((RANDOM % 400)))"
      kill -9 "$pid" 2>/dev/null || true
      wait "$pid" 2>/dev/null || rc=$?
      if [ "$rc" -eq 137 ]; then
        kills=$((kills + 1)); here=$((here + 1))
        # every 4th kill also leaves what a power cut would: a torn journal tail, a partial temp file
        if [ $((kills % 4)) -eq 0 ] && [ -d "$DIR" ]; then
          printf '{"payload":{"files":[{"path":"data/wp_0' >> "$DIR/journal.jsonl"
          mkdir -p "$DIR/data"; printf '{"campaign' > "$DIR/data/.wp_00001.json.tmp.99999"
        fi
        continue
      fi
    else
      "$BIN" "${args[@]}" >/dev/null 2>"$WORK/err" || rc=$?
    fi
    [ "$rc" -eq 0 ] && break
    [ "$rc" -eq 4 ] && continue   # a waypoint failed all retries: resume retries it
    echo "unexpected exit status $rc:" >&2; cat "$WORK/err" >&2; exit 1
  done
  out=$(/usr/bin/python3 "$WORK/verify.py" "$DIR" "$BIN")
  read -r nwp nreach nev nruns nrem ntorn ntmp <<< "$out"
  echo "campaign $campaigns: $nwp waypoints ($nreach reachable), $here kills, $nruns runs, $nev events: OK"
  tot_wp=$((tot_wp + nwp)); tot_events=$((tot_events + nev)); tot_runs=$((tot_runs + nruns))
  tot_rem=$((tot_rem + nrem)); tot_torn=$((tot_torn + ntorn)); tot_tmp=$((tot_tmp + ntmp))
done
end=$(date +%s.%N)
/usr/bin/python3 - <<PY
print(f"campaign crash bench: $kills SIGKILLs over $campaigns campaigns ($tot_wp waypoints), $procs processes "
      f"($tot_runs reached the journal), $tot_events journal events")
print("  every waypoint measured exactly once, every data file's SHA-256 matches the journal, no temp file left")
print(f"  re-measured (killed between 'reached' and a durable 'measured'): $tot_rem waypoints")
print(f"  torn journal tails truncated: $tot_torn, partial data files removed: $tot_tmp")
print(f"  wall time {$end - $start:.1f} s")
PY

# ---- resume to first motion on the 361-pose example ----
/usr/bin/python3 - "$BIN" "$SRC/examples/campaign-sphere.yaml" "$WORK/sphere" <<'PY'
import json, os, random, signal, statistics, subprocess, sys, time
binary, cfg, d = sys.argv[1:4]
journal = os.path.join(d, "journal.jsonl")

def events():
    try:
        return [json.loads(l) for l in open(journal) if l.endswith("\n")]
    except FileNotFoundError:
        return []

def wait_for(pred, timeout):
    t = time.monotonic()
    while time.monotonic() - t < timeout:
        if pred(events()):
            return True
        time.sleep(0.005)
    return False

# `campaign run` killed at random moments 0.5-2 s apart while it plans: the
# saved chunks (plan.partial.json) let it finish planning anyway.
random.seed(1)
t0 = time.monotonic()
plan_kills = 0
while not os.path.exists(os.path.join(d, "campaign.json")):
    p = subprocess.Popen([binary, "-q", "campaign", "run", cfg, "--journal", d], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        p.wait(timeout=random.uniform(0.5, 2.0))
    except subprocess.TimeoutExpired:
        if not os.path.exists(os.path.join(d, "campaign.json")):
            plan_kills += 1
        p.send_signal(signal.SIGKILL); p.wait()
    assert time.monotonic() - t0 < 900, "planning never finished under kills"
plan_s = time.monotonic() - t0
p = subprocess.Popen([binary, "-q", "campaign", "run", cfg, "--journal", d], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
assert wait_for(lambda ev: any(e["type"] == "reached" for e in ev), 60), "the run never moved"
p.send_signal(signal.SIGKILL); p.wait()
lat = []
for _ in range(5):
    n0 = len(events())
    t = time.monotonic()
    p = subprocess.Popen([binary, "-q", "campaign", "resume", "--journal", d], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ok = wait_for(lambda ev: any(e["type"] == "planned" for e in ev[n0:]), 120)
    lat.append(time.monotonic() - t)
    p.send_signal(signal.SIGKILL); p.wait()
    assert ok, "resume never moved"
print(f"361-pose example: planning completed under {plan_kills} SIGKILLs (0.5-2 s apart) in {plan_s:.1f} s; "
      f"resume to first motion: median {statistics.median(lat):.2f} s, max {max(lat):.2f} s over {len(lat)} resumes")
PY
