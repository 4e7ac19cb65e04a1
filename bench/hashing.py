"""Hashing throughput of a 100 MB array (hash_struct: dtype, shape, raw bytes).

    python bench/hashing.py     # prints a table, writes bench/results/hashing.json
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from mcflow.hashing import hash_struct

REPO = Path(__file__).resolve().parents[1]


def best(fn, repeat=5) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    rng = np.random.default_rng(0)
    rows = []
    for name, arr in (("float32 contiguous", rng.random(25_000_000, dtype=np.float32)),
                      ("uint8 image stack", rng.integers(0, 255, (100, 1000, 1000), dtype=np.uint8)),
                      ("float64 Fortran order (C copy)", np.asfortranarray(rng.random((3536, 3536)))),):
        secs = best(lambda arr=arr: hash_struct(arr))
        rows.append({"case": name, "bytes": arr.nbytes, "seconds": secs, "gb_per_s": arr.nbytes / secs / 1e9})
    print(f"{'case':26} {'MB':>8} {'ms':>8} {'GB/s':>7}")
    for r in rows:
        print(f"{r['case']:26} {r['bytes'] / 1e6:8.1f} {r['seconds'] * 1e3:8.1f} {r['gb_per_s']:7.2f}")
    print("target: >= 1 GB/s on a 100 MB array")
    out = REPO / "bench" / "results"
    out.mkdir(parents=True, exist_ok=True)
    (out / "hashing.json").write_text(json.dumps({"rows": rows, "target_gb_per_s": 1.0}, indent=2) + "\n")


if __name__ == "__main__":
    main()
