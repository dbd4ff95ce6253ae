#!/usr/bin/python3
"""Every key a configuration reader accepts is documented in docs/CONFIG.md.

The readers declare their keys in a few literal forms (known-key lists, the
section readers of the run/scan/campaign configs, per-key branches); this
check collects those literals from the reader sources and requires each key
to appear in docs/CONFIG.md as `key`. A key added to a reader without a line
in the documentation fails the test (CTest: Docs.EveryConfigKeyIsDocumented).

Usage: check_config_doc.py SOURCE_DIR     (prints 'N passed, M failed')
"""
import os
import re
import sys

READERS = [
    "src/pipelines/include/metrobot/pipelines/run_config.hpp",  # metrobot run CONFIG (config archive: serialize())
    "src/pipelines/include/metrobot/pipelines/campaign_config.hpp",  # campaign YAML: campaign, execution (config archive)
    "src/jobs/campaign_plan.cpp",      # campaign YAML: robot, trajectory (joints)
    "src/pipelines/include/metrobot/pipelines/acoustic_trajectory.hpp",  # trajectory acoustic_mesh (config archive)
    "src/pipelines/include/metrobot/pipelines/scan_config.hpp",  # scan run CONFIG (config archive: serialize())
    "src/pipelines/include/metrobot/pipelines/characterize_config.hpp",  # characterize CONFIG (config archive)
    "src/devices/service_options.cpp", # device service
    "src/devices/simulated_driver.cpp",       # driver simulated
    "src/devices/simulated_file_device.cpp",  # device simulated
    "src/devices/microphone_device.cpp",      # device microphone
    "src/devices/depth_camera_device.cpp",    # device depth_camera
    "src/devices/sound_card_device.cpp",      # device soundcard
    "src/devices/natnet_device.cpp",          # device natnet
    "src/devices/natnet_client.cpp",          # device natnet: the tracker's keys
    "src/devices/tracker_device.cpp",         # device tracker (simulated)
    "src/planning/environment.cpp",    # cell YAML
    "src/planning/trajectories.cpp",   # measurement trajectory YAML
    "src/planning/tool.cpp",           # tool.yaml
    "src/calibration/compliance.cpp",  # markers YAML: the tool load (mass_kg, com)
    "src/signal/recordings.cpp",       # recordings manifest (recordings.csv columns)
    "src/signal/include/metrobot/signal/recordings.hpp",  # recordings.yaml (config archive: serialize())
]

KEY = r"[a-z][a-z0-9_]*"
LIST_FORMS = [
    re.compile(r"known\[\]\s*=\s*\{([^}]*)\}"),
    re.compile(r"std::set<std::string>\s+\w+\s*=\s*\{([^}]*)\}"),
    re.compile(r"section\(\s*\"" + KEY + r"\"\s*,\s*\{([^}]*)\}"),
]
ONE_FORMS = [
    re.compile(r"\bs\.get\(\"(" + KEY + r")\""),
    re.compile(r"\ba\(\"(" + KEY + r")\","),           # config archive: a("key", field, "doc")
    re.compile(r"\ba\.section\(\"(" + KEY + r")\","),  # config archive: a.section("key", ...)
    re.compile(r"\b(?:named|pose6|vec3)\(a,\s*\"(" + KEY + r")\","),  # enum, pose and point keys
    re.compile(r"\ba\.(?:required|json_section|list)\(\"(" + KEY + r")\","),  # a.required / a.json_section / a.list
    re.compile(r"\bget\(\w+,\s*\"(" + KEY + r")\",\s*c\."),
    re.compile(r"\b(?:k|key)\s*[!=]=\s*\"(" + KEY + r")\""),
    re.compile(r"\bneed\(\"(" + KEY + r")\"\)"),
    re.compile(r"\bnumber\(\"(" + KEY + r")\","),
    re.compile(r"\b(?:robot|traj)\[\"(" + KEY + r")\"\]"),
]


def keys_of(text):
    keys = set()
    for f in LIST_FORMS:
        for m in f.finditer(text):
            keys.update(re.findall(r"\"(" + KEY + r")\"", m.group(1)))
    for f in ONE_FORMS:
        keys.update(m.group(1) for m in f.finditer(text))
    return keys


def main():
    src = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "..")
    doc = open(os.path.join(src, "docs", "CONFIG.md")).read()
    # `key`, `section.key`, `objects[].key`: every name inside back-quotes counts.
    documented = set()
    for quoted in re.findall(r"`([^`\n]+)`", doc):
        if re.fullmatch(r"[a-z0-9_.\[\]]+", quoted):
            documented.update(re.findall(KEY, quoted))
    passed = failed = 0
    for r in READERS:
        text = open(os.path.join(src, r)).read()
        keys = {k for k in keys_of(text) if not k.endswith("_sha256")}  # records, not configuration
        if not keys:
            print("FAIL %s: no key found (did the reader change its form? update this check)" % r)
            failed += 1
            continue
        for k in sorted(keys):
            if k in documented:
                passed += 1
            else:
                failed += 1
                print("FAIL %s accepts `%s`, not documented in docs/CONFIG.md" % (r, k))
    print("%d passed, %d failed" % (passed, failed))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
