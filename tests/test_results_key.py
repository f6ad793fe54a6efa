"""A run's cache key (bench/results/key.py).

- the key is the run's own inputs: configuration, controller, episode code, libraries;
- the episode code is the source of what runs an episode, nothing else (a new scenario or a
  metric window reruns nothing), and its hash is stable;
- the recorded versions are the libraries' and this project's.
"""

from __future__ import annotations

from bench.results import key
from bench.results.key import code_version, config_hash


def test_code_version_is_a_stable_hash():
    """The real version: a hash of the sources, stable between calls."""
    assert code_version() == code_version() and len(code_version()) == 16
    assert len(key.metrics_version()) == 16 and key.metrics_version() != code_version()


def test_cache_key_covers_the_episode_code_only(tmp_path):
    """The episode sources are benchcore/ (but its file I/O), dynamics/, controllers/,
    bench/sim/, bench/robots/, the gain design, the episode's assembly and mjcf/; the
    scenarios, the configuration, the metrics, claims, report, pipeline and CLI are not among
    them (a new scenario or metric window reruns nothing)."""
    root = key.ROOT
    assert (root / "bench" / "results" / "key.py").is_file()  # the checkout's root
    rel = {p.relative_to(root).as_posix() for p in key.episode_sources()}
    for must in ("benchcore/params.py", "benchcore/stacked.py", "dynamics/model.py",
                 "controllers/kelly.py", "bench/sim/loop.py", "bench/robots/base.py",
                 "bench/experiments/design.py", "bench/experiments/episode.py",
                 "mjcf/rt_robot/rt_robot.xml"):
        assert must in rel, must
    for never in ("bench/evaluation/metrics.py", "bench/experiments/scenarios.py",
                  "bench/experiments/config.py", "bench/evaluation/claims.py",
                  "bench/pipeline/suite.py", "bench/pipeline/execute.py",
                  "bench/results/key.py", "bench/results/cache.py", "bench/cli/main.py",
                  "bench/reporting/report.py", "mjcf/rt_robot/README.md", *key.NOT_EPISODE):
        assert never not in rel, never
    ground = {p.relative_to(root).as_posix() for p in (root / "benchcore").glob("*.py")}
    assert ground == {r for r in rel if r.startswith("benchcore/")} | set(key.NOT_EPISODE)
    for entry in key.EPISODE_SOURCES:  # the list cannot rot silently
        assert (root / entry).exists(), entry
    for m in key.METRICS_SOURCES:
        assert (root / m).is_file(), m
    # every module of bench.evaluation that the metrics import is part of their version
    import ast

    tree = ast.parse((root / key.METRICS_SOURCES[0]).read_text("utf-8"))
    imported = {f"{n.module.replace('.', '/')}.py" for n in ast.walk(tree)
                if isinstance(n, ast.ImportFrom) and n.module
                and n.module.startswith("bench.evaluation.")}
    assert imported <= set(key.METRICS_SOURCES), imported - set(key.METRICS_SOURCES)

    # on a copy of the tree: editing the metrics or the scenarios changes only what it should
    for p in [*key.episode_sources(), *(root / m for m in key.METRICS_SOURCES),
              root / "bench/experiments/scenarios.py"]:
        q = tmp_path / p.relative_to(root)
        q.parent.mkdir(parents=True, exist_ok=True)
        q.write_bytes(p.read_bytes())

    def code() -> str:
        return key.hash_files(key.episode_sources(tmp_path), tmp_path)

    before = code()
    (tmp_path / "bench/experiments/scenarios.py").write_text("# a new scenario\n", "utf-8")
    (tmp_path / key.METRICS_SOURCES[0]).write_text("# a new metric window\n", "utf-8")
    assert code() == before
    (tmp_path / "bench/sim/loop.py").write_text("# another loop\n", "utf-8")
    assert code() != before


def test_cache_key_is_the_runs_inputs():
    """config_hash: the configuration, the controller, the episode code and the libraries."""
    libs = {"mujoco": "1", "pinocchio": "2", "numpy": "3"}
    base = config_hash({"a": 1.0}, "kelly", "v", libs)
    assert base == config_hash({"a": 1.0}, "kelly", "v", dict(libs)) and len(base) == 16
    assert len({base, config_hash({"a": 2.0}, "kelly", "v", libs),
                config_hash({"a": 1.0}, "pd", "v", libs),
                config_hash({"a": 1.0}, "kelly", "w", libs),
                config_hash({"a": 1.0}, "kelly", "v", {**libs, "mujoco": "1.1"})}) == 5


def test_versions_are_the_libraries_and_the_project():
    v = key.versions()
    assert {k: v[k] for k in key.LIBRARIES} == {k: key.library_versions()[k] for k in key.LIBRARIES}
    assert v[key.PROJECT_KEY] == key.project_version()


def test_a_user_model_file_is_part_of_the_key(tmp_path):
    """A robot from a file outside the package's models: editing the file changes the key;
    the package's own robots carry no file hash (their files are in the code version)."""
    from pathlib import Path

    from bench.results.key import config_hash, model_files
    from bench.robots import ROBOTS
    from bench.robots.arm.from_file import arm_robot

    f = tmp_path / "mine.xml"
    src = (Path(__file__).with_name("data") / "arms" / "arm3.xml").read_text()
    f.write_text(src)
    name = "file_key_test_mine"
    try:
        arm_robot(name, f)
        cfg = {"robot": name, "duration": 1.0}
        before = config_hash(cfg, "pd", "v", {})
        assert list(model_files(name)) == [str(f.resolve())]
        f.write_text(src + "\n<!-- edited -->\n")
        assert config_hash(cfg, "pd", "v", {}) != before
    finally:
        ROBOTS.pop(name, None)
    assert model_files("puma560") == {} and model_files("rt_robot") == {}
