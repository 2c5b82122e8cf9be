"""Run mypy on the three packages; fail when it reports more errors than the baseline.

The baseline (``.ci/mypy-baseline``, one integer) may only shrink: lower it when errors are
fixed; never raise it.
"""

import pathlib
import re
import subprocess
import sys

root = pathlib.Path(__file__).resolve().parent.parent
baseline = int((root / ".ci" / "mypy-baseline").read_text().split()[0])
run = subprocess.run([sys.executable, "-m", "mypy", "ocp", "models", "solvers"], cwd=root,
                     capture_output=True, text=True)
found = re.search(r"Found (\d+) errors?", run.stdout)
count = int(found.group(1)) if found else (0 if run.returncode == 0 else -1)
if count < 0:
    print(run.stdout + run.stderr)
    sys.exit("mypy did not run")
print(f"mypy: {count} errors (baseline {baseline})")
if count > baseline:
    print(run.stdout)
    sys.exit(f"mypy: {count} errors, more than the baseline of {baseline}")
