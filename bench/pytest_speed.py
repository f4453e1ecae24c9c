"""The pytest-benchmark speed tests, run once and written as a result file (issue 24: every documented speed
from a result file).

    python bench/pytest_speed.py

Runs ``python -m pytest bench/test_speed_core.py bench/test_speed_estimators.py bench/test_speed_sim.py
bench/test_speed_can.py --benchmark-enable`` with pytest-benchmark's JSON output, and writes
bench/results/pytest_speed.md: per benchmark, its rounds and the min, median and mean time, and per sample
where the test records it (``extra_info["us_per_sample"]``, from the mean). The JSON itself is kept beside it
(pytest_speed.json: pytest-benchmark's machine and commit information included).
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from provenance import write_result

BENCH = Path(__file__).resolve().parent
FILES = ("test_speed_core.py", "test_speed_estimators.py", "test_speed_sim.py", "test_speed_can.py")


def _time(seconds: float) -> str:
    return f"{seconds * 1e3:.1f} ms" if seconds < 1.0 else f"{seconds:.2f} s"


def main() -> None:
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "bench.json"
        subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *(str(BENCH / f) for f in FILES),
                        "--benchmark-enable", f"--benchmark-json={out}"], cwd=BENCH.parent, check=True)
        doc = json.loads(out.read_text())
    (BENCH / "results" / "pytest_speed.json").write_text(json.dumps(doc, indent=1) + "\n")
    lines = ["# The pytest-benchmark speed tests", "",
             f"`python bench/pytest_speed.py` ({time.perf_counter() - start:.0f} s): `python -m pytest "
             + " ".join(f"bench/{f}" for f in FILES) + " --benchmark-enable`, once; pytest-benchmark's own JSON beside "
             "this file (pytest_speed.json).", "",
             "| benchmark | rounds | min | median | mean | per sample (mean) |", "| --- | --- | --- | --- | --- | --- |"]
    for b in doc["benchmarks"]:
        st = b["stats"]
        us = b.get("extra_info", {}).get("us_per_sample")
        per = f"{us:.3f} us" if us is not None else "-"
        lines.append(f"| {b['fullname'].split('/')[-1]} | {st['rounds']} | {_time(st['min'])} | {_time(st['median'])} | "
                     f"{_time(st['mean'])} | {per} |")
    text = "\n".join(lines) + "\n"
    write_result(BENCH / "results" / "pytest_speed.md", text)
    print(text)


if __name__ == "__main__":
    main()
