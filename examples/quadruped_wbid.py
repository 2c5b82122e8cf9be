"""Solo12 takes one step under prioritised whole-body inverse dynamics (Hutter 2018).

The scenario lives in ``ocp.demos.wbid`` (see its docstring); this script runs it:

    python examples/quadruped_wbid.py                 # figure into examples/out/
    python examples/quadruped_wbid.py --rate 1000 --out /tmp/wbid
"""

import sys

from ocp.demos.wbid import main

if __name__ == "__main__":
    sys.exit(main())
