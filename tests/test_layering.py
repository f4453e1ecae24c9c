import doctest
import subprocess
import sys

import imubench.measures.metrics

FORBIDDEN = ("h5py", "ezc3d", "mujoco", "can", "cantools", "matplotlib", "rich", "vqf", "imubench.io", "imubench.sim", "imubench.hwdrivers")


def test_pure_core_imports_no_io_or_heavy_libraries():
    code = (
        "import sys, imubench.core, imubench.core.earth, imubench.core.markers, imubench.measures.metrics, imubench.pipeline.score, imubench.sync, imubench.pipeline.evaluation, "
        "imubench.estimators.ic3, imubench.sync.audit, imubench.sync.gross, imubench.sync.physics; "
        f"print([m for m in {FORBIDDEN!r} if m in sys.modules])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "[]"


def test_metrics_doctest():
    result = doctest.testmod(imubench.measures.metrics)
    assert result.attempted > 0 and result.failed == 0


def test_the_command_line_starts_without_its_heavy_libraries():
    """``imubench --help`` and the score path's modules load none of the libraries that take a second to
    import; each subcommand imports what it uses (bench/startup.py times it)."""
    code = (
        "import sys, runpy\n"
        "sys.argv = ['imubench', '--help']\n"
        "try:\n    runpy.run_module('imubench', run_name='__main__')\nexcept SystemExit:\n    pass\n"
        "import imubench.pipeline.loading, imubench.pipeline.evaluation, imubench.sync.fast, imubench.io\n"
        "heavy = sorted(m for m in ('scipy.spatial', 'scipy.optimize', 'can', 'cantools', 'matplotlib', 'numba', 'h5py', "
        "'mujoco', 'dask', 'rich', 'rosbags', 'pandas', 'pyarrow') if m in sys.modules)\n"
        "print('HEAVY', heavy)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert "HEAVY []" in out, out[-500:]


# -- the house (issue 23): layers, no cycle, no private reach-through, rooms of a readable size -------------------

import ast  # noqa: E402
from pathlib import Path  # noqa: E402

SRC = Path(__file__).resolve().parents[1] / "src" / "imubench"
DRIVERS = Path(__file__).resolve().parents[1] / "hwdrivers"
#: Bottom to top (docs/architecture.md): a package imports only from its own rank or below.
RANKS = {"imubench": 0, "core": 0, "io": 1, "estimators": 2, "sync": 2, "measures": 2, "sim": 3, "health": 3, "pipeline": 4,
         "report": 5, "experiments": 6, "cli": 7, "hwdrivers": 8, "__main__": 9}
#: The floors above the pipeline, and what they may import: the bottom (core, io), each other downwards, and the faces
#: (a package's __init__) of the pipeline and of the registries beside it; never a room of the pipeline, sync or measures.
UPPER = ("report", "experiments", "cli", "hwdrivers")
FACES = ("imubench", "imubench.pipeline", "imubench.estimators", "imubench.sim", "imubench.health", "imubench.io")


def _modules() -> dict[str, Path]:
    found = {}
    for base, package in ((SRC, "imubench"), (DRIVERS, "imubench.hwdrivers")):
        for path in base.rglob("*.py"):
            parts = [*package.split("."), *path.relative_to(base).with_suffix("").parts]
            found[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return found


def _statements(modules: dict[str, Path]) -> list[tuple[str, str, str]]:
    """(importer, the module the statement names, the name it takes or "") for every import statement, those inside
    functions too, and every registry string ``"module:NAME"`` (its name marked :data:`REGISTERED`)."""
    out = []
    for name, path in modules.items():
        package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                base = ".".join(package[: len(package) - node.level + 1] + ([node.module] if node.module else [])) if node.level else node.module
                out += [(name, base, alias.name) for alias in node.names]
            elif isinstance(node, ast.Import):
                out += [(name, alias.name, "") for alias in node.names]
            elif isinstance(node, ast.Constant) and isinstance(node.value, str) and REGISTRY_STRING.fullmatch(node.value):
                target, _, attr = node.value.partition(":")  # a registry's "module:NAME" is an import made later
                out.append((name, target, attr + REGISTERED))
    return [(a, b, n) for a, b, n in out if b == "imubench" or b.startswith("imubench.")]


def _imports(modules: dict[str, Path]) -> list[tuple[str, str, str]]:
    """(importer, imported module, imported name or "") for every import: ``from X import Y`` imports the module X.Y
    where there is one."""
    out = []
    for a, b, n in _statements(modules):
        full = f"{b}.{n}"
        out.append((a, full, "") if n and not n.endswith(REGISTERED) and full in modules else (a, b, n))
    return out


#: the mark of an edge that a registry's string makes: it counts for the layers and the faces, not for module cycles (an
#: entry imports its registry's types, the registry names the entry to import it when used)
REGISTERED = " (registered)"
REGISTRY_STRING = __import__("re").compile(r"imubench(\.[a-z_0-9]+)+:[A-Za-z_][A-Za-z_0-9]*")


def _unit(module: str) -> str:
    parts = module.split(".")
    return "hwdrivers" if parts[1:2] == ["hwdrivers"] else parts[1] if len(parts) > 1 else "imubench"


def test_the_layers_hold_and_nothing_imports_upward_or_in_a_circle():
    modules = _modules()
    edges = _imports(modules)
    upward = [f"{a} -> {b}" for a, b, _ in edges if RANKS[_unit(b)] > RANKS[_unit(a)]]
    assert upward == []
    assert {_unit(m) for m in modules} <= set(RANKS)
    # nothing under src/imubench imports the drivers or names them (a registry string "module:NAME" is an import too)
    assert [f"{a} -> {b}" for a, b, _ in edges if _unit(a) != "hwdrivers" and _unit(b) == "hwdrivers"] == []
    assert [str(p.relative_to(SRC)) for p in SRC.rglob("*.py") if "hwdrivers" in p.read_text()] == []
    # no cycle between packages either (those of one rank may import each other)
    units: dict[str, set[str]] = {}
    for a, b, _ in edges:
        if _unit(a) != _unit(b):
            units.setdefault(_unit(a), set()).add(_unit(b))
    assert [f"{u} <-> {v}" for u in units for v in units[u] if u < v and u in units.get(v, ())] == []
    graph: dict[str, set[str]] = {}
    for a, b, n in edges:
        if b in modules and b != a and not n.endswith(REGISTERED):
            graph.setdefault(a, set()).add(b)
    # a cycle: a module reachable from itself (depth-first, three colours)
    state, cycle = {}, []

    def visit(m: str, path: list[str]) -> None:
        state[m] = "open"
        for n in sorted(graph.get(m, ())):
            if state.get(n) == "open":
                cycle.append(path[path.index(n):] + [n] if n in path else [m, n])
            elif n not in state:
                visit(n, path + [n])
        state[m] = "done"

    for m in sorted(modules):
        if m not in state:
            visit(m, [m])
    assert cycle == []


def test_the_floors_above_the_pipeline_enter_it_by_its_face():
    """report, experiments, the command line and the drivers import the bottom (core, io), each other downwards, and the
    faces of the pipeline and the registries beside it: never a room of the pipeline, sync or measures."""
    modules = _modules()
    # the module each statement names (from X import name: X, a face where it is one; import X; a registry's "X:NAME")
    named = [(a, b) for a, b, _ in _statements(modules) if _unit(a) in UPPER]
    past = [f"{a} -> {b}" for a, b in named if _unit(b) not in UPPER and _unit(b) not in ("core", "io") and b not in FACES]
    assert past == []
    assert set(__import__("imubench.pipeline").pipeline.__all__) >= {"evaluate", "calibrate", "Session", "ScoreResult", "METHODS",
                                                                   "scoring_kind", "Rig", "Alignment", "group_of"}


def test_no_module_reaches_into_another_packages_private_names():
    modules = _modules()

    def private(name: str) -> bool:
        return name.startswith("_") and not name.startswith("__")

    reach = [f"{a} imports {b}{'.' + n if n else ''}" for a, b, n in _imports(modules)
             if _unit(a) != _unit(b) and (private(n) or any(private(part) for part in b.split(".")))]
    assert reach == []


def test_the_pipeline_and_every_command_module_are_of_a_readable_size():
    def lines(path: Path) -> int:
        return len(path.read_text().splitlines())

    assert lines(SRC / "pipeline" / "evaluation.py") < 300
    assert {str(p.relative_to(SRC)): lines(p) for p in SRC.rglob("*.py") if lines(p) > 600} == {}
    assert sorted(p.name for p in SRC.glob("*.py")) == ["__init__.py", "__main__.py"]  # no module loose at the root
    assert {p.name: lines(p) for p in (SRC / "cli").glob("*.py") if lines(p) >= 300} == {}
    assert not (SRC / "io" / "_text.py").exists()


#: A command line flag in a text: two dashes at a word's start, then a lower-case name (``--mask-unhealthy``, ``--rig``).
FLAG = __import__("re").compile(r"(?<![\w-])--[a-z][a-z0-9-]+")


def test_the_library_below_the_command_line_speaks_no_flags():
    """Every module below the command line (errors, findings, flags, failure reasons, docstrings) names the arguments of
    its functions, not the flags of the command line: a Python caller never typed them. The command line turns an error's
    ``option`` into its flag (``cli.common.OPTION_FLAGS``)."""
    below = [p for p in SRC.rglob("*.py") if RANKS[p.relative_to(SRC).parts[0] if len(p.relative_to(SRC).parts) > 1 else "imubench"]
             < RANKS["cli"]]
    assert len(below) > 80 and FLAG.search("unless --accept-weak") and not FLAG.search("a---b, x--y")
    found = [f"{p.relative_to(SRC)}:{n}: {m}" for p in below for n, line in enumerate(p.read_text().splitlines(), 1)
             for m in FLAG.findall(line)]
    assert found == []


def test_the_drivers_reach_the_command_line_through_its_entry_point_group():
    """record and emulate are declared in pyproject.toml as an outside plugin's subcommands would be; a plugin declared but
    not importable (a source tree without the drivers) costs its own subcommands, not the command line."""
    import tomllib

    from imubench.cli import main as cli_main

    declared = tomllib.loads((SRC.parents[1] / "pyproject.toml").read_text())["project"]["entry-points"]["imubench.commands"]
    assert declared == {"record": "imubench.hwdrivers.commands:RECORD", "emulate": "imubench.hwdrivers.commands:EMULATE"}
    assert not set(declared) & set(cli_main.BUILTIN)

    class Broken:
        name, value, group = "broken", "no_such_package.commands:COMMAND", "imubench.commands"

        def load(self):
            raise ModuleNotFoundError("No module named 'no_such_package'")

    registry = cli_main.COMMANDS
    found = registry._entry_points()
    try:
        registry._found = [*found, Broken()]
        import contextlib
        import io as stdio

        err = stdio.StringIO()
        with contextlib.redirect_stderr(err):
            parser = cli_main.build_parser()
        assert "'broken' (no_such_package.commands:COMMAND) cannot be loaded" in err.getvalue()
        assert parser.parse_args(["simulate", "A", "--out", "x"]).command == "simulate"
    finally:
        registry.refresh()


def test_the_architecture_document_draws_the_packages_as_they_are():
    """docs/architecture.md's picture of the floors: every package, at the rank the layering test holds, and no other."""
    import re

    doc = (SRC.parents[1] / "docs" / "architecture.md").read_text()
    block = doc[doc.index("```\n 8  hwdrivers/"):]
    block = block[: block.index("```", 3)]
    drawn, rank = {}, None
    for line in block.splitlines()[1:]:
        m = re.match(r"^ (\d) {2}(\S+)", line) or re.match(r"^ {4}([a-z_]+/)", line)
        if m is None:
            continue
        if len(m.groups()) == 2:
            rank, name = int(m.group(1)), m.group(2)
        else:
            name = m.group(1)
        drawn[name.rstrip("/")] = rank
    packages = {p.parent.name for p in SRC.glob("*/__init__.py")} | {"hwdrivers"}
    assert drawn == {name: RANKS[name] for name in packages}
