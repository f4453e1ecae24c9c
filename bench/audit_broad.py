"""`imubench audit` on the BROAD trials the repository ships, as a result file (issue 22's audit; issue 24).

    python bench/audit_broad.py

Runs ``imubench audit data/broad`` in a fresh process and writes its table (audit.md) with the command's wall
time to bench/results/audit_broad.md. Its first finding is BROAD's clock: the optical stream 1/240 s
(4.17 ms) early against the gyro (docs/sync.md).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

from provenance import write_result

REPO = Path(__file__).resolve().parents[1]


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "imubench", "-q", "audit", str(REPO / "data" / "broad"), "--out", f"{tmp}/audit"],
                       check=True, cwd=REPO)
        wall = time.perf_counter() - start
        table = Path(tmp, "audit", "audit.md").read_text()
    text = ("# `imubench audit` on the shipped BROAD trials\n\n"
            f"`python bench/audit_broad.py`: `imubench audit data/broad --out DIR`, {wall:.1f} s as a whole process. Each "
            "parameter that physics measures against the dataset's own synchronisation and alignment, with its 1-sigma and "
            "the verdict on the dataset's claim.\n\n" + table
            + "\nData: BROAD, Laidig et al., Data 6(7):72, 2021, CC BY 4.0.\n")
    write_result(Path(__file__).parent / "results" / "audit_broad.md", text)
    print(text)


if __name__ == "__main__":
    main()
