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

Numbers are equal to a stated tolerance, not to the bit (issue 41: a compiled kernel or a reordered sum moves
last bits): in JSON and CSV files each number is held by what its key or column names (:data:`TOLERANCES`:
degrees to 1e-6, seconds to 1e-9, ppm to 1e-6, a quaternion to 1e-7 deg of rotation (one component: 1e-9), any
other number to a relative 1e-9); the commands' output and every text file must be the same, so every printed figure is the same
at its printed precision, and statuses, flags and findings are the same words. The report gives the largest
difference of each kind.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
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


#: Each kind of number, the rule that tells it by its key (or CSV column), and how far two runs may differ (absolute,
#: in the number's unit; ``relative``: a share of the larger magnitude). First match wins.
TOLERANCES: tuple[tuple[str, re.Pattern[str], float], ...] = (
    ("quaternion component", re.compile(r"^q[wxyz]$"), 1e-9),
    ("quaternion, deg of rotation", re.compile(r"(^|_)q(_|$)|quat|q_wxyz"), 1e-7),
    ("degrees", re.compile(r"deg"), 1e-6),
    ("ppm", re.compile(r"ppm"), 1e-6),
    ("milliseconds", re.compile(r"(^|_)ms($|_)"), 1e-6),
    ("seconds", re.compile(r"(^|_)s$|_s_|offset|latency|delay"), 1e-9),
    ("relative", re.compile(r""), 1e-9),
)


def tolerance_of(key: str) -> tuple[str, float]:
    """The kind of number ``key`` names and its tolerance (:data:`TOLERANCES`)."""
    return next((kind, tol) for kind, rule, tol in TOLERANCES if rule.search(key.lower()))


def _quaternion_deg(a, b) -> float:
    """The angle between two scalar-first quaternions, degrees: ``4 asin(|a - b| / 2)`` of the nearer sign, which keeps
    its digits for the smallest angles (``acos`` of their dot product rounds below about 1e-6 deg to 0)."""
    na, nb = math.sqrt(sum(x * x for x in a)), math.sqrt(sum(x * x for x in b))
    if not (na > 0 and nb > 0):
        return math.inf
    u, v = [x / na for x in a], [x / nb for x in b]
    chord = min(math.dist(u, v), math.dist(u, [-x for x in v]))
    return math.degrees(4.0 * math.asin(min(1.0, chord / 2.0)))


def _kind(key: str, whole_quaternion: bool = False) -> tuple[str, float]:
    """:func:`tolerance_of` ``key``, where a quaternion's key names one component unless ``whole_quaternion``."""
    kind, tol = tolerance_of(key)
    if kind.startswith("quaternion") and not whole_quaternion:  # one component: its rotation is not at hand
        return TOLERANCES[0][0], TOLERANCES[0][2]
    return kind, tol


def _differences(kind: str, u, v):
    """How far the numbers ``u`` and ``v`` (arrays) are apart by ``kind``'s rule: absolute, or ``relative`` to the larger
    magnitude; 0 where both are NaN, infinite where one is."""
    import numpy as np

    u, v = np.asarray(u, dtype=float), np.asarray(v, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        diff = np.where(np.isnan(u) & np.isnan(v), 0.0, np.abs(u - v))
        if kind == "relative":
            diff = np.where(diff > 0, diff / np.maximum(np.maximum(np.abs(u), np.abs(v)), 1e-300), 0.0)
    return np.where(np.isnan(diff), np.inf, diff)


class Numbers:
    """The numbers two documents compare by (:func:`compare_numbers`): the largest difference of each kind, and the
    first one past its tolerance (``key path: a against b, tolerance``), or None."""

    def __init__(self) -> None:
        self.largest: dict[str, float] = {}
        self.first_past: str | None = None

    def record(self, where: str, kind: str, tol: float, diff: float, a, b) -> bool:
        """Note one difference ``diff`` of ``kind`` (between ``a`` and ``b``, at ``where``); whether it is within ``tol``."""
        self.largest[kind] = max(self.largest.get(kind, 0.0), diff)
        if not diff <= tol:
            if self.first_past is None:
                self.first_past = f"{where}: {a!r} against {b!r} ({kind}, tolerance {tol:g})"
            return False
        return True

    def see(self, path: str, key: str, a, b) -> None:
        """Two numbers, or two quaternions (lists of 4 under a quaternion's key, held by their angle)."""
        whole = isinstance(a, list) and isinstance(b, list) and len(a) == len(b) == 4
        kind, tol = _kind(key, whole)
        diff = _quaternion_deg(a, b) if kind.startswith("quaternion,") else float(_differences(kind, a, b))
        self.record(path, kind, tol, diff, a, b)


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def compare_numbers(a, b, numbers: Numbers, path: str = "", key: str = "") -> bool:
    """Whether documents ``a`` and ``b`` (parsed JSON) hold the same keys, strings and booleans and numbers within
    their tolerance; ``numbers`` records the differences (a quaternion, a list of 4 under a ``q_`` key, by its angle)."""
    if isinstance(a, dict) and isinstance(b, dict):
        if list(a) != list(b):
            if numbers.first_past is None:
                numbers.first_past = f"{path or '/'}: keys {sorted(set(a) ^ set(b))} in one only"
            return False
        return all([compare_numbers(a[k], b[k], numbers, f"{path}/{k}", k) for k in a])
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            if numbers.first_past is None:
                numbers.first_past = f"{path}: {len(a)} items against {len(b)}"
            return False
        if len(a) == 4 and all(_is_number(x) for x in (*a, *b)) and tolerance_of(key)[0].startswith("quaternion"):
            numbers.see(path, key, [float(x) for x in a], [float(x) for x in b])
            return numbers.first_past is None
        return all([compare_numbers(x, y, numbers, f"{path}/{i}", key) for i, (x, y) in enumerate(zip(a, b))])
    if _is_number(a) and _is_number(b):
        numbers.see(path, key, float(a), float(b))
        return numbers.first_past is None
    if a != b and numbers.first_past is None:
        numbers.first_past = f"{path}: {a!r} against {b!r}"
    return a == b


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


def _same_file(root_a: Path, root_b: Path, name: str, numbers: Numbers) -> bool | None:
    """Whether the two runs' output ``name`` holds the same content, its numbers within their tolerances (recorded in
    ``numbers``; None: a PNG, compared by :func:`_pixels`)."""
    a, b = root_a / name, root_b / name
    suffix = a.suffix.lower()
    if suffix == ".pdf":
        def undated(p: Path) -> bytes:
            return re.sub(rb"/CreationDate \(D:[^)]*\)", b"", p.read_bytes())

        return undated(a) == undated(b)
    if suffix == ".json":
        return compare_numbers(_json(json.loads(a.read_text()), root_a), _json(json.loads(b.read_text()), root_b), numbers, name)
    if suffix == ".png":
        return None
    if suffix in (".csv", ".parquet") and a.parent.name != "plots":
        import numpy as np
        import pandas as pd

        if suffix == ".csv":  # a table's "# key: value" lines before its header are words: the same, exactly
            def comments(p: Path, root: Path) -> list[str]:
                return [_text(line, root) for line in p.read_text(errors="replace").splitlines() if line.startswith("#")]

            if comments(a, root_a) != comments(b, root_b):
                numbers.first_past = numbers.first_past or f"{name}: its # lines differ"
                return False
        read = (lambda p: pd.read_csv(p, comment="#")) if suffix == ".csv" else pd.read_parquet
        x, y = read(a), read(b)
        drop = [c for c in ("runtime_s", "job", "recording") if c in x.columns]
        key = [c for c in ("trial", "seed", "device", "method", "estimator", "total_rmse_deg") if c in x.columns]
        x, y = (t.drop(columns=drop).sort_values(key).reset_index(drop=True) if key else t.drop(columns=drop) for t in (x, y))
        if list(x.columns) != list(y.columns) or len(x) != len(y):
            return False
        same = True
        for column in x.columns:
            if x[column].dtype.kind in "fiu" and y[column].dtype.kind in "fiu":
                u, v = x[column].to_numpy(float), y[column].to_numpy(float)
                kind, tol = _kind(column)
                diff = _differences(kind, u, v)
                if len(diff):
                    worst = int(np.argmax(diff))
                    same &= numbers.record(f"{name}, column {column}, row {worst}", kind, tol, float(diff[worst]),
                                           float(u[worst]), float(v[worst]))
            elif not x[column].equals(y[column]):
                same = False
                if numbers.first_past is None:
                    numbers.first_past = f"{name}, column {column}: its values differ"
        return same
    return _text(a.read_text(errors="replace"), root_a) == _text(b.read_text(errors="replace"), root_b)


def _by_command(log: dict) -> dict:
    """A run's commands keyed by their document and words (the n-th time a command is run in a document, past the first,
    gets `` (n)``): a block added or removed in a document renumbers the blocks after it, not the commands."""
    out, seen = {}, {}
    for key, value in log.items():
        block, _, command = key.partition(" :: ")
        name = f"{block.split('#')[0]} :: {command}"
        seen[name] = seen.get(name, 0) + 1
        out[name if seen[name] == 1 else f"{name} ({seen[name]})"] = value
    return out


def compare(a: Path, b: Path, report: Path | None) -> int:
    ca, cb = (_by_command(json.loads((p / "_commands.json").read_text())) for p in (a, b))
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
    numbers: dict[str, Numbers] = {}
    verdicts = {}
    for n in names:
        if n in fa and n in fb and fa[n] != fb[n]:
            numbers[n] = Numbers()
            verdicts[n] = _same_file(a, b, n, numbers[n])
    differ = [n for n, v in verdicts.items() if v is False]
    largest: dict[str, float] = {}
    for seen in numbers.values():
        for kind, value in seen.largest.items():
            largest[kind] = max(largest.get(kind, 0.0), value)
    pngs = {n: _pixels(a / n, b / n) for n in verdicts if n.lower().endswith(".png")}
    lines.append(f"- Files: {len(names)} written (besides the batch job files); {len(same_bytes)} byte for byte the same, "
                 f"{sum(v is True for v in verdicts.values())} the same but for run times, the run's folder, row order, a PDF's creation "
                 f"date or numbers within their tolerances, {len(pngs)} PNG figures with some pixels different, "
                 f"{len(differ)} different, {len(missing)} in one run only" + (":" if differ or missing or pngs else "."))
    lines += [f"  - PNG, {share:.1%} of its pixels differ: `{n}`" for n, share in pngs.items()]
    lines += [f"  - differs: `{n}`" + (f": {numbers[n].first_past}" if numbers[n].first_past else "") for n in differ]
    lines += [f"  - only in one: `{n}`" for n in missing]
    if largest:
        tol = {kind: t for kind, _, t in TOLERANCES}
        lines.append("- The largest difference of each kind of number over the files compared (tolerance): "
                     + "; ".join(f"{kind} {value:.3g} ({tol.get(kind, TOLERANCES[-1][2]):g})" for kind, value in sorted(largest.items())) + ".")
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
