"""The wheel holds the models and data: installed outside the repository, a scenario runs."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_wheel_runs_a_scenario_outside_the_repository(tmp_path):
    wheels, target, elsewhere = tmp_path / "wheels", tmp_path / "site", tmp_path / "elsewhere"
    elsewhere.mkdir()
    src = tmp_path / "src"  # a copy: an in-tree build would leave build/ in the checkout
    skip = shutil.ignore_patterns(".venv", ".git", "build", "dist", "*.egg-info", "__pycache__",
                                  ".*_cache", ".hypothesis", "tests", "docs", "examples")

    def ignore(folder: str, names: list[str]) -> set[str]:  # a results folder, not bench/results
        return set(skip(folder, names)) | ({"results"} & set(names) if Path(folder) == ROOT
                                           else set())

    shutil.copytree(ROOT, src, ignore=ignore)
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "-w",
                    str(wheels), str(src)], check=True, capture_output=True)
    (wheel,) = wheels.glob("adaptive_bench-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    models = sorted(n for n in names if n.startswith("bench/_mjcf/"))
    shipped = sorted(f"bench/_mjcf/{p.relative_to(ROOT / 'mjcf').as_posix()}"
                     for p in (ROOT / "mjcf").rglob("*") if p.is_file())
    assert models == shipped
    assert {"bench/data/claims.toml", "bench/data/figures.toml"} <= set(names)
    assert {"bench/results/cache.py", "bench/pipeline/suite.py", "benchcore/jsonio.py"} <= set(names)
    assert {f"{p}/py.typed" for p in ("bench", "benchcore", "dynamics", "controllers")} <= set(names)
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                    "--target", str(target), str(wheel)], check=True, capture_output=True)
    env = {**os.environ, "PYTHONPATH": str(target)}
    probe = subprocess.run(
        [sys.executable, "-c", "import bench, bench.sim.models as p; print(bench.__file__); "
         "print(p.MJCF_DIR)"], cwd=elsewhere, env=env, capture_output=True, text=True,
        check=True)
    module, mjcf = probe.stdout.split()
    assert Path(module).is_relative_to(target) and Path(mjcf) == target / "bench" / "_mjcf"
    run = subprocess.run(
        [sys.executable, "-m", "bench", "run", "rt-equivalent", "--controller", "kelly",
         "--set", "duration=0.2", "--json"], cwd=elsewhere, env=env, capture_output=True,
        text=True)
    assert run.returncode == 0, run.stderr
    installed = json.loads(run.stdout)
    here = subprocess.run(  # the same run from the checkout gives the same numbers
        [sys.executable, "-m", "bench", "run", "rt-equivalent", "--controller", "kelly",
         "--set", "duration=0.2", "--json"], cwd=ROOT, capture_output=True, text=True,
        check=True)
    checkout = json.loads(here.stdout)
    assert installed["scenario"] == "rt-equivalent" and installed["complete"]
    assert installed["rms_error"] == checkout["rms_error"] and installed["rms_error"][0] > 0


def test_license_citation_changelog_and_typed_markers():
    """The MIT licence pyproject.toml names, a CITATION.cff that parses with the fields GitHub
    reads, a changelog, and a py.typed marker in each package, shipped as package data."""
    import tomllib

    import yaml

    project = tomllib.loads((ROOT / "pyproject.toml").read_text("utf-8"))
    assert project["project"]["license"] == "MIT"
    text = (ROOT / "LICENSE").read_text("utf-8")
    assert text.startswith("MIT License") and "the adaptive-bench authors" in text
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text("utf-8"))
    assert cff["cff-version"] == "1.2.0" and cff["license"] == "MIT"
    assert cff["version"] == project["project"]["version"] and cff["authors"] and cff["title"]
    assert (ROOT / "CHANGELOG.md").read_text("utf-8").startswith("# Changelog")
    data = project["tool"]["setuptools"]["package-data"]
    for pkg in ("bench", "benchcore", "dynamics", "controllers"):
        assert (ROOT / pkg / "py.typed").is_file() and "py.typed" in data[pkg], pkg
