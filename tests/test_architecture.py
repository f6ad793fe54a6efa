"""The package's layers: every import goes down (or sideways), and no module imports itself
back through others.

Every module of ``bench/`` and ``controllers/`` is parsed with :mod:`ast`; the graph has an
edge for each absolute (or relative) import of a ``bench.*`` or ``controllers.*`` module,
wherever it stands (module level or inside a function). The layers, lowest first:

    benchcore  <  dynamics  <  controllers
    <  bench.errors, bench.paths, bench.resources, bench.progress  <  bench.sim  <  bench.robots
    <  bench.experiments  <  bench.evaluation  <  bench.results  <  bench.identification
    <  bench.studies
    <  bench.video  <  bench.gym  <  bench.reporting  <  bench.pipeline  <  bench.perf
    <  bench.cli  <  bench.__main__

(``benchcore`` holds the atomic writes and strict JSON every floor uses.) Inside the packages
``bench.results`` and ``bench.pipeline`` the modules are layered too:

    bench.results:   npz, key, rows  <  cache, tables, tidy
    bench.pipeline:  jobs, lock, folder  <  execute, workers  <  pool, outputs  <  suite

A module may import only from its own layer or a lower one; the graph has no cycle;
``benchcore`` (plain numpy), ``dynamics`` (+ Pinocchio) and ``controllers`` import neither
``bench`` nor MuJoCo nor matplotlib, and ``benchcore`` not Pinocchio either; nothing but
``bench.__main__`` (and ``bench.cli`` itself) imports ``bench.cli``. No module of the
packages is longer than :data:`MAX_LINES` (one concept per module, docs/architecture.md) unless
it is a data table of :data:`DATA_TABLES`. The checks are tested on synthetic graphs and trees
too (a planted upward import, a planted cycle, a planted long module), so that they cannot
pass vacuously.
"""

from __future__ import annotations

import ast
from collections.abc import Iterable
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("benchcore", "dynamics", "controllers", "bench")
#: the layers, lowest first; a module belongs to the longest prefix that names it
LAYERS: tuple[tuple[str, ...], ...] = (
    ("benchcore",),
    ("dynamics",),
    ("controllers",),
    ("bench.errors", "bench.paths", "bench.resources", "bench.progress", "bench.blas"),
    ("bench.sim",),
    ("bench.robots",),
    ("bench.experiments",),
    ("bench.evaluation",),
    ("bench.results", "bench.results.npz", "bench.results.key", "bench.results.rows"),
    ("bench.results.cache", "bench.results.tables", "bench.results.tidy"),
    ("bench.identification",),
    ("bench.studies", "bench.mc"),
    ("bench.video",),
    ("bench.gym",),
    ("bench.reporting",),
    ("bench.leaderboard",),
    ("bench.pipeline", "bench.pipeline.jobs", "bench.pipeline.lock", "bench.pipeline.folder"),
    ("bench.pipeline.execute", "bench.pipeline.workers"),
    ("bench.pipeline.pool", "bench.pipeline.outputs"),
    ("bench.pipeline.suite",),
    ("bench.perf",),
    ("bench.cli",),
    ("bench.__main__",),
)
#: packages the lower floors must not import (they are plain numpy, + Pinocchio above benchcore)
CONTROLLERS_FORBIDDEN = ("bench", "mujoco", "matplotlib")
FORBIDDEN: dict[str, tuple[str, ...]] = {
    "benchcore": (*CONTROLLERS_FORBIDDEN, "pinocchio", "dynamics", "controllers"),
    "dynamics": (*CONTROLLERS_FORBIDDEN, "controllers"),
    "controllers": CONTROLLERS_FORBIDDEN,
}

#: the most lines a module of the packages may have: one concept per module (~100-350 lines)
MAX_LINES = 400
#: modules allowed past :data:`MAX_LINES` because they are data tables (values and their
#: sources, no logic to split), dotted name -> what the table holds. None today: every module
#: is within the limit (the data modules, e.g. bench.robots.panda_real_data, are shorter). An
#: entry must name a module that exists and is over the limit (:func:`test_data_tables_are_real`)
DATA_TABLES: dict[str, str] = {}

Graph = dict[str, set[str]]


# =================================================================================================
# the graph
# =================================================================================================
def module_files(root: Path = ROOT) -> dict[str, Path]:
    """Every module of the packages: dotted name -> file."""
    out = {}
    for pkg in PACKAGES:
        for p in sorted((root / pkg).rglob("*.py")):
            parts = p.relative_to(root).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            out[name] = p
    return out


def _resolve(name: str, modules: Iterable[str]) -> str:
    """The most specific known module of a dotted name (``a.b.c`` -> ``a.b`` if ``c`` is an
    attribute of ``a.b``)."""
    known = set(modules)
    while name and name not in known and "." in name:
        name = name.rsplit(".", 1)[0]
    return name


def imports_of(name: str, path: Path, modules: Iterable[str] = ()) -> list[tuple[str, int]]:
    """Every imported module name of a file (absolute, relative ones made absolute), with its
    line, wherever the import statement stands; ``from a import b`` gives ``a.b`` when that is
    one of ``modules``, else ``a``."""
    known = set(modules)
    tree = ast.parse(path.read_text("utf-8"), filename=str(path))
    is_pkg = path.name == "__init__.py"
    out: list[tuple[str, int]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                pkg = name.split(".") if is_pkg else name.split(".")[:-1]
                pkg = pkg[: len(pkg) - (node.level - 1)]
                base = ".".join([*pkg, base] if base else pkg)
            subs = [f"{base}.{a.name}" for a in node.names if f"{base}.{a.name}" in known]
            if len(subs) < len(node.names):  # some names are attributes of ``base``
                subs.append(base)
            out += [(m, node.lineno) for m in subs]
    return out


def build_graph(root: Path = ROOT) -> tuple[Graph, dict[str, list[tuple[str, int]]]]:
    """The import graph between the packages' modules, and every import of each module (all
    packages, for the third-party checks)."""
    files = module_files(root)
    graph: Graph = {m: set() for m in files}
    raw: dict[str, list[tuple[str, int]]] = {}
    for m, p in files.items():
        raw[m] = imports_of(m, p, files)
        for target, _ in raw[m]:
            if target.split(".")[0] in PACKAGES:
                t = _resolve(target, files)
                if t != m:
                    graph[m].add(t)
    return graph, raw


# =================================================================================================
# the checks (pure functions of a graph, tested on synthetic ones below)
# =================================================================================================
def layer_of(module: str) -> int | None:
    """The layer of a module (its longest matching prefix), or None if none matches; the
    package ``bench`` itself (its ``__init__``, which imports nothing) is in the lowest."""
    if module == "bench":
        return 0
    best: tuple[int, int] | None = None
    for i, prefixes in enumerate(LAYERS):
        for pre in prefixes:
            if module == pre or module.startswith(pre + "."):
                if best is None or len(pre) > best[1]:
                    best = (i, len(pre))
    return None if best is None else best[0]


def unplaced(graph: Graph) -> list[str]:
    """Modules of no layer (a new subpackage must be given one)."""
    return sorted(m for m in graph if layer_of(m) is None)


def upward(graph: Graph) -> list[tuple[str, str]]:
    """Edges to a higher layer."""
    bad = []
    for a, targets in graph.items():
        la = layer_of(a)
        for b in targets:
            lb = layer_of(b)
            if la is not None and lb is not None and lb > la:
                bad.append((a, b))
    return sorted(bad)


def cycles(graph: Graph) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:  # iterative enough for a package's depth
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in graph.get(v, ()):
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out)


def cli_importers(graph: Graph) -> list[tuple[str, str]]:
    """Edges into ``bench.cli`` from anything but ``bench.__main__`` and ``bench.cli``."""
    def is_cli(m: str) -> bool:
        return m == "bench.cli" or m.startswith("bench.cli.")

    return sorted((a, b) for a, ts in graph.items() for b in ts
                  if is_cli(b) and not is_cli(a) and a != "bench.__main__")


def forbidden_in_controllers(raw: dict[str, list[tuple[str, int]]]) -> list[str]:
    """Imports of the lower floors (benchcore, dynamics, controllers) they must not make."""
    return sorted(f"{m}:{line} imports {t}" for m, ims in raw.items()
                  if m.split(".")[0] in FORBIDDEN for t, line in ims
                  if t.split(".")[0] in FORBIDDEN[m.split(".")[0]])


def line_counts(root: Path = ROOT) -> dict[str, int]:
    """Lines of every module of the packages (as ``wc -l`` counts them), by dotted name."""
    return {m: len(p.read_text("utf-8").splitlines()) for m, p in module_files(root).items()}


def long_modules(counts: dict[str, int], limit: int = MAX_LINES,
                 allowed: Iterable[str] = ()) -> list[str]:
    """``"module: N lines"`` for each module over ``limit`` lines that is not ``allowed``."""
    ok = set(allowed)
    return sorted(f"{m}: {n} lines" for m, n in counts.items() if n > limit and m not in ok)


# =================================================================================================
# the real package
# =================================================================================================
@pytest.fixture(scope="module")
def real() -> tuple[Graph, dict[str, list[tuple[str, int]]]]:
    return build_graph()


def test_the_graph_is_real(real):
    """The parse finds the modules and the imports it must (module level and in functions)."""
    graph, _ = real
    assert {"bench.pipeline.suite", "bench.cli.main", "bench.studies.tar", "controllers.kelly",
            "bench.__main__", "bench.experiments.runid", "benchcore.jsonio"} <= set(graph)
    assert "bench.cli.main" in graph["bench.__main__"]
    assert "bench.pipeline.suite" in graph["bench.cli.commands"]  # imported inside cmd_bench
    assert "bench.studies.registry" in graph["bench.pipeline.jobs"]
    assert {"benchcore.jsonio", "bench.results.npz"} <= graph["bench.results.cache"]
    assert graph["bench.results"] == graph["bench.pipeline"] == set()  # they only document


def test_the_inner_layers_are_ordered():
    """Within a package, the longest prefix decides: the suite above the pool above one job."""
    assert layer_of("bench.results") == layer_of("bench.results.npz") < layer_of(
        "bench.results.cache") < layer_of("bench.studies.tar")
    assert layer_of("bench.reporting.report") < layer_of("bench.pipeline.jobs") < layer_of(
        "bench.pipeline.execute") < layer_of("bench.pipeline.pool") < layer_of(
        "bench.pipeline.suite") < layer_of("bench.perf")
    assert upward({"bench.pipeline.execute": {"bench.pipeline.pool"}}) == [
        ("bench.pipeline.execute", "bench.pipeline.pool")]


def test_every_module_has_a_layer(real):
    assert unplaced(real[0]) == []


def test_no_upward_import(real):
    bad = upward(real[0])
    assert not bad, "imports into a higher layer:\n" + "\n".join(f"  {a} -> {b}" for a, b in bad)


def test_no_cycle(real):
    found = cycles(real[0])
    assert not found, "import cycles:\n" + "\n".join("  " + " <-> ".join(c) for c in found)


def test_only_main_imports_the_cli(real):
    assert cli_importers(real[0]) == []


def test_controllers_import_no_bench_mujoco_or_matplotlib(real):
    assert forbidden_in_controllers(real[1]) == []


def test_no_module_over_the_line_limit():
    """Every module of benchcore/, dynamics/, controllers/ and bench/ has at most MAX_LINES
    lines, data tables of DATA_TABLES aside: split a longer one by job."""
    bad = long_modules(line_counts(), MAX_LINES, DATA_TABLES)
    assert not bad, (f"modules over {MAX_LINES} lines (split them by job, one concept each):\n"
                     + "\n".join("  " + b for b in bad))


def test_data_tables_are_real():
    """The allow-list cannot rot: each entry is a module of the packages that needs it."""
    counts = line_counts()
    for m in DATA_TABLES:
        assert m in counts, f"DATA_TABLES names {m}, which is not a module"
        assert counts[m] > MAX_LINES, f"{m} has {counts[m]} lines: drop it from DATA_TABLES"


# =================================================================================================
# the checks on synthetic graphs: they catch what they must
# =================================================================================================
CLEAN: Graph = {
    "bench.errors": {"benchcore.errors"},
    "benchcore.errors": set(),
    "bench.studies.tar": {"bench.studies.registry", "bench.results"},
    "bench.studies.registry": {"bench.experiments.runid"},
    "bench.experiments.runid": {"bench.errors"},
    "bench.results": {"bench.sim.episode"},
    "bench.sim.episode": set(),
    "bench.pipeline": {"bench.studies.tar", "bench.results"},
    "bench.cli.main": {"bench.pipeline", "bench.cli.options"},
    "bench.cli.options": set(),
    "bench.__main__": {"bench.cli.main"},
}


def test_synthetic_clean_graph_passes():
    assert upward(CLEAN) == [] and cycles(CLEAN) == [] and cli_importers(CLEAN) == []
    assert unplaced(CLEAN) == []


def test_planted_upward_import_fails():
    """A study importing the pipeline (what the layering forbids), even without a cycle."""
    g = {k: set(v) for k, v in CLEAN.items()}
    g["bench.studies.tar"].add("bench.pipeline")
    assert upward(g) == [("bench.studies.tar", "bench.pipeline")]
    assert cycles(g) == [["bench.pipeline", "bench.studies.tar"]]
    g = {k: set(v) for k, v in CLEAN.items()}
    g["bench.sim.episode"].add("bench.experiments.runid")  # no cycle, still upward
    assert upward(g) == [("bench.sim.episode", "bench.experiments.runid")] and cycles(g) == []
    g = {k: set(v) for k, v in CLEAN.items()}
    g["benchcore.errors"].add("bench.errors")  # controllers are below all of bench
    assert ("benchcore.errors", "bench.errors") in upward(g)


def test_planted_cycle_within_a_layer_fails():
    g = {k: set(v) for k, v in CLEAN.items()}
    g["bench.studies.registry"].add("bench.studies.tar")
    assert upward(g) == [] and cycles(g) == [["bench.studies.registry", "bench.studies.tar"]]


def test_planted_cli_import_fails():
    g = {k: set(v) for k, v in CLEAN.items()}
    g["bench.pipeline"].add("bench.cli.options")
    assert cli_importers(g) == [("bench.pipeline", "bench.cli.options")]
    assert ("bench.pipeline", "bench.cli.options") in upward(g)


def test_planted_unplaced_module_fails():
    assert unplaced({**CLEAN, "bench.newthing": set()}) == ["bench.newthing"]


def test_parse_finds_imports_inside_functions(tmp_path):
    """The real parser on a synthetic tree: a function-level upward import and a relative one
    are edges; controllers importing mujoco is caught."""
    for rel, text in {
        "bench/__init__.py": "",
        "bench/pipeline/__init__.py": "",
        "bench/pipeline/pool.py": "",
        "bench/studies/__init__.py": "",
        "bench/studies/tar.py": "def f():\n    from bench.pipeline.pool import run_jobs\n",
        "bench/studies/tuning.py": "from . import tar\nfrom .tar import f\n",
        "controllers/__init__.py": "",
        "controllers/kelly.py": "import numpy\n\ndef g():\n    import mujoco.viewer\n",
    }.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(text)
    graph, raw = build_graph(tmp_path)
    assert graph["bench.studies.tar"] == {"bench.pipeline.pool"}
    assert graph["bench.studies.tuning"] == {"bench.studies.tar"}
    assert upward(graph) == [("bench.studies.tar", "bench.pipeline.pool")]
    assert forbidden_in_controllers(raw) == ["controllers.kelly:4 imports mujoco.viewer"]


def test_planted_long_module_fails(tmp_path):
    """The real line count on a synthetic tree: a module one line over the limit is reported,
    one at the limit is not, nor an allowed data table."""
    for rel, n in {"bench/__init__.py": 0, "bench/long.py": MAX_LINES + 1,
                   "bench/edge.py": MAX_LINES, "dynamics/__init__.py": 0,
                   "dynamics/table.py": 2 * MAX_LINES}.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text("x = 0\n" * n)
    counts = line_counts(tmp_path)
    assert counts["bench.long"] == MAX_LINES + 1 and counts["bench.edge"] == MAX_LINES
    assert long_modules(counts) == [f"bench.long: {MAX_LINES + 1} lines",
                                    f"dynamics.table: {2 * MAX_LINES} lines"]
    assert long_modules(counts, allowed=["dynamics.table"]) == [
        f"bench.long: {MAX_LINES + 1} lines"]
