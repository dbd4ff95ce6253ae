#!/usr/bin/python3
"""The report checker must fail on what it claims to catch: a page with a
script error, an unsized inline SVG, a broken image, a blank section; and
pass on a page without them. Run by CTest (Report.CheckerCatchesBrokenPages)."""
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
CHECK = os.path.join(HERE, "check_report.py")

GOOD = """<!DOCTYPE html><html><head><title>good</title></head><body>
<h2 id="one">One</h2><p>Text of the first section.</p>
<svg width="300" height="120" viewBox="0 0 300 120"><rect x="10" y="10" width="200" height="80" fill="#2a6"/></svg>
<h2 id="two">Two</h2><p>Second section.</p>
<svg viewBox="0 0 100 50" width="400"><circle cx="50" cy="25" r="20" fill="#a26"/></svg>
</body></html>"""

BAD = """<!DOCTYPE html><html><head><title>bad</title></head><body>
<h2 id="one">One</h2><svg><rect width="10" height="10"/></svg><img src="missing.png">
<script>undefined_function();</script>
<h2 id="two" style="margin-top:3000px; color:white"></h2>
</body></html>"""


def check(html):
    with tempfile.TemporaryDirectory() as d:
        page = os.path.join(d, "report.html")
        with open(page, "w") as f:
            f.write(html)
        p = subprocess.run(["/usr/bin/python3", CHECK, page, os.path.join(d, "out")], capture_output=True, text=True)
        with open(os.path.join(d, "out", "render.json")) as f:
            return p.returncode, json.load(f), p.stdout


def main():
    passed = failed = 0
    rc, res, out = check(GOOD)
    for ok, what in [(rc == 0, "good page passes: " + out), (res["screenshots"] == 2, "two section pictures"),
                     (res["pictures"] == 2, "two pictures"), (res["console_messages"] == 0, "no console message")]:
        passed, failed = (passed + 1, failed) if ok else (passed, failed + 1)
        if not ok:
            print("FAIL", what)
    rc, res, out = check(BAD)
    text = "\n".join(res["failures"])
    for ok, what in [(rc == 1, "bad page fails"), ("undefined_function" in text, "script error reported"),
                     ("neither width/height nor viewBox" in text, "unsized svg reported"),
                     ("did not load" in text, "broken image reported"),
                     ("renders blank" in text, "blank section reported")]:
        passed, failed = (passed + 1, failed) if ok else (passed, failed + 1)
        if not ok:
            print("FAIL", what, "\n", out)
    print("%d passed, %d failed" % (passed, failed))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
