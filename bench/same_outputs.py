"""The same outputs before and after a change that should not change them (issue 23's redesign).

Run every documented command block of the README and the tutorial (as tests/test_docs_run.py does: the
set-up lines and the hardware blocks left out) with one installed imubench, and record each command's exit
status, its standard output and every file it wrote; then compare two such runs.

    python bench/same_outputs.py run OUT_A --imubench /path/to/old/.venv/bin/imubench --repo /path/to/old/checkout
    python bench/same_outputs.py run OUT_B
    python bench/same_outputs.py compare OUT_A OUT_B [--out bench/results/same_outputs.md]

The comparison takes out what differs between any two runs: wall times in the text, ``runtime_s`` in JSON,
the folder the run was made in, the order of a batch's rows (jobs finish in any order), the creation date
matplotlib stamps into each PDF; the PNG figures that differ are reported with the share of their pixels that do.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import re
import subprocess
import sys
from pathlib import Path

from provenance import write_result

REPO = Path(__file__).resolve().parents[1]
DOCS = ("README.md", "docs/tutorial.md")
sys.path.insert(0, str(REPO / "tests"))
from test_docs_run import blocks, not_run  # noqa: E402 - the blocks as the documentation test reads them


def run(out: Path, imubench: str, repo: Path) -> None:
    out.mkdir(parents=True, exist_ok=False)
    log = {}
    for doc in DOCS:
        work = out / doc.replace("/", "_")
        work.mkdir()
        for name in ("examples", "data"):
            (work / name).symlink_to(repo / name)
        for block, commands in blocks(doc, repo):
            if not_run(commands):
                continue
            for argv in commands:
                r = subprocess.run([imubench, *argv[1:]], cwd=work, capture_output=True, text=True)
                log[f"{block} :: {' '.join(argv)}"] = {"rc": r.returncode, "stdout": r.stdout}
                print(block, r.returncode, " ".join(argv)[:100], flush=True)
    files = {str(p.relative_to(out)): hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(out.rglob("*"))
             if p.is_file() and not any(part in ("examples", "data") for part in p.relative_to(out).parts[1:2])}
    (out / "_commands.json").write_text(json.dumps(log, indent=1))
    (out / "_files.json").write_text(json.dumps(files, indent=1))


def _text(s: str, root: Path) -> str:
    s = s.replace(str(root), "ROOT")
    s = re.sub(r"\b\d+\.\d+ s\b", "T s", s)
    return re.sub(r"\(\d+(\.\d+)? s\.?\)", "(T s)", s)


def _json(doc, root: Path):
    if isinstance(doc, dict):
        return {k: _json(v, root) for k, v in doc.items() if k not in ("runtime_s", "timing_s")}
    if isinstance(doc, list):
        return [_json(v, root) for v in doc]
    return doc.replace(str(root), "ROOT") if isinstance(doc, str) else doc


def _pixels(a: Path, b: Path) -> float:
    """The share of the pixels that differ between two PNG figures (1 where their sizes differ)."""
    import matplotlib.image as mpimg
    import numpy as np

    x, y = mpimg.imread(a), mpimg.imread(b)
    return float((np.abs(x - y).sum(axis=-1) > 0).mean()) if x.shape == y.shape else 1.0


def _job_docs(root: Path, folder: str) -> list[str]:
    """A batch's job files as a sorted list of their documents (their names hash the run's folder)."""
    docs = []
    for p in sorted((root / folder).glob("*.json")):
        rows = _json(json.loads(p.read_text()), root)
        for row in rows if isinstance(rows, list) else [rows]:
            if isinstance(row, dict):
                row.pop("job", None)
                row.pop("recording", None)
        docs.append(json.dumps(rows, sort_keys=True))
    return sorted(docs)


def _same_file(root_a: Path, root_b: Path, name: str) -> bool | None:
    """Whether the two runs' output ``name`` holds the same content (None: a PNG, compared by :func:`_pixels`)."""
    a, b = root_a / name, root_b / name
    suffix = a.suffix.lower()
    if suffix == ".pdf":
        def undated(p: Path) -> bytes:
            return re.sub(rb"/CreationDate \(D:[^)]*\)", b"", p.read_bytes())

        return undated(a) == undated(b)
    if suffix == ".json":
        return _json(json.loads(a.read_text()), root_a) == _json(json.loads(b.read_text()), root_b)
    if suffix == ".png":
        return None
    if suffix in (".csv", ".parquet") and a.parent.name != "plots":
        import pandas as pd

        read = pd.read_csv if suffix == ".csv" else pd.read_parquet
        x, y = read(a), read(b)
        drop = [c for c in ("runtime_s", "job", "recording") if c in x.columns]
        key = [c for c in ("trial", "seed", "device", "method", "estimator", "total_rmse_deg") if c in x.columns]
        x, y = (t.drop(columns=drop).sort_values(key).reset_index(drop=True) if key else t.drop(columns=drop) for t in (x, y))
        return x.equals(y)
    return _text(a.read_text(errors="replace"), root_a) == _text(b.read_text(errors="replace"), root_b)


def compare(a: Path, b: Path, report: Path | None) -> int:
    ca, cb = (json.loads((p / "_commands.json").read_text()) for p in (a, b))
    lines = [f"# The same outputs: {a} against {b}", "", f"`python bench/same_outputs.py compare {a} {b}` "
             "(each run made by `python bench/same_outputs.py run DIR`; see its docstring for what is taken out).", ""]
    cmd_diff = [k for k in ca if k not in cb or ca[k]["rc"] != cb[k]["rc"] or _text(ca[k]["stdout"], a) != _text(cb[k]["stdout"], b)]
    lines.append(f"- Commands: {len(ca)} run, {len(ca) - len(cmd_diff)} with the same exit status and output" + (":" if cmd_diff else "."))
    lines += [f"  - differs: `{k}`" for k in cmd_diff]
    fa, fb = (json.loads((p / "_files.json").read_text()) for p in (a, b))
    job_folders = sorted({str(Path(n).parent) for n in (*fa, *fb) if Path(n).parent.name == "jobs"})
    jobs_same = [f for f in job_folders if _job_docs(a, f) == _job_docs(b, f)]
    fa, fb = ({n: h for n, h in f.items() if str(Path(n).parent) not in job_folders} for f in (fa, fb))
    names = sorted(set(fa) | set(fb))
    missing = [n for n in names if n not in fa or n not in fb]
    same_bytes = [n for n in names if n in fa and n in fb and fa[n] == fb[n]]
    verdicts = {n: _same_file(a, b, n) for n in names if n in fa and n in fb and fa[n] != fb[n]}
    differ = [n for n, v in verdicts.items() if v is False]
    pngs = {n: _pixels(a / n, b / n) for n in verdicts if n.lower().endswith(".png")}
    lines.append(f"- Files: {len(names)} written (besides the batch job files); {len(same_bytes)} byte for byte the same, "
                 f"{sum(v is True for v in verdicts.values())} the same but for run times, the run's folder, row order or a PDF's creation "
                 f"date, {len(pngs)} PNG figures with some pixels different, "
                 f"{len(differ)} different, {len(missing)} in one run only" + (":" if differ or missing or pngs else "."))
    lines += [f"  - PNG, {share:.1%} of its pixels differ: `{n}`" for n, share in pngs.items()]
    lines += [f"  - differs: `{n}`" for n in differ] + [f"  - only in one: `{n}`" for n in missing]
    lines.append(f"- Batch job files: {len(jobs_same)} of {len(job_folders)} job folders hold the same jobs (compared as documents: "
                 "a job file's name hashes the run's folder)" + (":" if len(jobs_same) < len(job_folders) else "."))
    lines += [f"  - differs: `{f}`" for f in job_folders if f not in jobs_same]
    text = "\n".join(lines) + "\n"
    print(text, end="")
    if report is not None:
        write_result(report, text)
    return 1 if cmd_diff or differ or missing or len(jobs_same) < len(job_folders) else 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run")
    r.add_argument("out", type=Path)
    r.add_argument("--imubench", default=str(Path(sys.executable).with_name("imubench")))
    r.add_argument("--repo", type=Path, default=REPO, help="the checkout whose docs, examples and data are run")
    c = sub.add_parser("compare")
    c.add_argument("a", type=Path)
    c.add_argument("b", type=Path)
    c.add_argument("--out", type=Path)
    args = parser.parse_args()
    if args.command == "run":
        run(args.out, args.imubench, args.repo)
        return 0
    return compare(args.a, args.b, args.out)


if __name__ == "__main__":
    raise SystemExit(main())
