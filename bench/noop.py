"""No-op rerun of the demo: seconds beyond interpreter start-up.

    python bench/noop.py        # prints a table, writes bench/results/noop.json
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
REPEAT = 7


def timed(args, cwd) -> float:
    t0 = time.perf_counter()
    subprocess.run(args, cwd=cwd, check=True, capture_output=True)
    return time.perf_counter() - t0


def main() -> None:
    with tempfile.TemporaryDirectory() as d:
        run = [sys.executable, "-m", "mcflow", "run", str(REPO / "graphs" / "demo.yaml"), "-q"]
        first = timed(run, d)
        bare = [timed([sys.executable, "-c", "pass"], d) for _ in range(REPEAT)]
        noop = [timed(run, d) for _ in range(REPEAT)]
    res = {"first_run_s": first, "interpreter_s": statistics.median(bare), "noop_rerun_s": statistics.median(noop)}
    res["noop_beyond_interpreter_s"] = res["noop_rerun_s"] - res["interpreter_s"]
    res["target_s"] = 0.5
    print(f"{'measure':34} {'seconds':>8}")
    for k in ("first_run_s", "interpreter_s", "noop_rerun_s", "noop_beyond_interpreter_s"):
        print(f"{k:34} {res[k]:8.3f}")
    print(f"target: no-op rerun beyond start-up < {res['target_s']} s -> "
          f"{'met' if res['noop_beyond_interpreter_s'] < res['target_s'] else 'NOT met'}")
    out = REPO / "bench" / "results"
    out.mkdir(parents=True, exist_ok=True)
    (out / "noop.json").write_text(json.dumps(res, indent=2) + "\n")


if __name__ == "__main__":
    main()
