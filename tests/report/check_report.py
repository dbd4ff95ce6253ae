#!/usr/bin/python3
"""Renders an HTML report in headless Chromium (Debian's `chromium`) as a
person would open it, and checks what a text search cannot:

  - the page loads with no console message (the reports carry no script, so
    any message is an error: a broken inline SVG, a missing resource);
  - every picture (inline <svg>, <img>) is laid out with a non-zero size, and
    every <svg> says its own size (width/height or viewBox) instead of falling
    back to the browser's 300 x 150 default;
  - the whole page is screenshotted (OUTDIR/page.png) and cut into one
    picture per section (every <h2>/<h3> with an id, to the next heading),
    OUTDIR/sections/NN-id.png, each checked not to be blank, for a person to
    look at.

Usage: check_report.py REPORT.html OUTDIR     (exit 0 ok, 1 a check failed)
"""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
FLAGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--allow-file-access-from-files",
         "--no-first-run", "--disable-extensions", "--enable-logging=stderr", "--v=0"]

CHECK_PAGE = """<!DOCTYPE html><html><body>
<iframe id="f" src="%s" style="width:1100px;height:900px"></iframe><pre id="out"></pre>
<script>
document.getElementById('f').addEventListener('load', () => {
  const d = document.getElementById('f').contentDocument;
  const pictures = [];
  for (const el of d.querySelectorAll('svg, img')) {
    if (el.tagName.toLowerCase() === 'svg' && el.parentElement.closest('svg')) continue;  // nested svg
    const r = el.getBoundingClientRect();
    const svg = el.tagName.toLowerCase() === 'svg';
    pictures.push({tag: el.tagName.toLowerCase(), width: r.width, height: r.height,
                   sized: svg ? (el.hasAttribute('viewBox') || (el.hasAttribute('width') && el.hasAttribute('height'))) : true,
                   loaded: svg ? true : (el.complete && el.naturalWidth > 0)});
  }
  const sections = [];
  const top = (el) => el.getBoundingClientRect().top + d.defaultView.scrollY;
  for (const h of d.querySelectorAll('h2[id], h3[id]')) sections.push({id: h.id, level: h.tagName, text: h.textContent, top: top(h)});
  const height = d.documentElement.scrollHeight;
  document.getElementById('out').textContent = 'RESULT' + JSON.stringify({title: d.title, pictures, sections, height}) + 'END';
});
</script></body></html>"""


def run(args, timeout=120):
    return subprocess.run([CHROMIUM] + FLAGS + args, capture_output=True, text=True, timeout=timeout)


def main():
    if len(sys.argv) != 3:
        print(__doc__)
        return 2
    report, outdir = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    if not os.path.exists(CHROMIUM):
        print("check_report: chromium is not installed (scripts/setup.sh installs it)")
        return 1
    shutil.rmtree(os.path.join(outdir, "sections"), ignore_errors=True)
    os.makedirs(os.path.join(outdir, "sections"), exist_ok=True)
    failures = []
    with tempfile.TemporaryDirectory() as tmp:
        check = os.path.join(os.path.dirname(report), ".render_check.html")
        with open(check, "w") as f:
            f.write(CHECK_PAGE % os.path.basename(report))
        try:
            p = run(["--virtual-time-budget=10000", "--user-data-dir=" + tmp, "--dump-dom", "file://" + check])
        finally:
            os.remove(check)
    m = re.search(r"RESULT(.*)END", p.stdout)
    if not m:
        print("check_report: the page did not load (no result from the check page)\n" + p.stderr[-2000:])
        return 1
    res = json.loads(m.group(1))
    console = [l for l in p.stderr.splitlines() if ":CONSOLE" in l]
    for l in console:
        failures.append("console: " + l.split("]", 1)[-1].strip())
    if not res["pictures"]:
        failures.append("no picture in the report")
    for i, pic in enumerate(res["pictures"]):
        if not (pic["width"] > 0 and pic["height"] > 0):
            failures.append("picture %d (%s) has no size: %gx%g" % (i, pic["tag"], pic["width"], pic["height"]))
        if not pic["sized"]:
            failures.append("picture %d (svg) has neither width/height nor viewBox" % i)
        if not pic["loaded"]:
            failures.append("picture %d (img) did not load" % i)
    # The whole page in one tall screenshot, then one crop per section (from
    # its heading to the next one), checked not to be blank.
    import cv2  # Debian's python3-opencv
    import numpy as np
    page = os.path.join(outdir, "page.png")
    height = int(min(max(res["height"], 900), 30000))
    with tempfile.TemporaryDirectory() as tmp:
        q = run(["--user-data-dir=" + tmp, "--window-size=1100,%d" % height, "--screenshot=" + page, "file://" + report])
    img = cv2.imread(page) if os.path.exists(page) else None
    shots = 0
    if img is None:
        failures.append("no screenshot of the page: " + q.stderr[-500:])
    else:
        secs = res["sections"]
        for k, s in enumerate(secs):
            y0 = max(0, int(s["top"]) - 10)
            if y0 >= img.shape[0] - 10:
                continue  # below the screenshot's height limit: not pictured (not a blank section)
            y1 = int(secs[k + 1]["top"]) - 10 if k + 1 < len(secs) else img.shape[0]
            y1 = min(max(y1, y0 + 50), img.shape[0], y0 + 4000)
            crop = img[y0:y1]
            png = os.path.join(outdir, "sections", "%02d-%s.png" % (k, s["id"][:60]))
            if crop.size == 0 or float(np.std(crop)) < 5.0:
                failures.append("section '%s' renders blank" % s["text"])
                continue
            cv2.imwrite(png, crop)
            shots += 1
    summary = {"report": report, "title": res["title"], "pictures": len(res["pictures"]),
               "sections": len(res["sections"]), "screenshots": shots, "console_messages": len(console),
               "failures": failures}
    with open(os.path.join(outdir, "render.json"), "w") as f:
        json.dump(summary, f, indent=1)
    print("check_report: %s: %d pictures, %d sections, %d screenshots in %s, %d console messages" %
          (res["title"], len(res["pictures"]), len(res["sections"]), shots, outdir, len(console)))
    for x in failures:
        print("  FAIL " + x)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
