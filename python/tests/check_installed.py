#!/usr/bin/python3
"""The package scripts/setup.sh installed is this build's: `import metrobot`
with Debian's /usr/bin/python3, no PYTHONPATH, from outside the source tree,
loads an extension byte-identical to build/python/metrobot's.

  /usr/bin/python3 python/tests/check_installed.py BUILD/python/metrobot
"""
import filecmp
import glob
import os
import subprocess
import sys

built = sys.argv[1]
env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
out = subprocess.run([sys.executable, "-c", "import metrobot, metrobot._metrobot as m; print(m.__file__)"],
                     cwd="/", env=env, capture_output=True, text=True)
if out.returncode != 0:
    sys.exit(f"import metrobot failed (run scripts/setup.sh, which installs it):\n{out.stderr}")
installed = out.stdout.strip()
mine = glob.glob(os.path.join(built, "_metrobot*.so"))
if not mine:
    sys.exit(f"no extension under {built}")
if not filecmp.cmp(installed, mine[0], shallow=False):
    sys.exit(f"{installed} is not this build's {mine[0]} (run scripts/setup.sh to install it)")
print(f"import metrobot -> {installed} (this build's)")
