"""``python -m bench mc``: a small study through the command line, and its refusals."""

from __future__ import annotations

import json

import pytest

from bench.cli.main import main


def test_mc_command_runs_a_paired_study(tmp_path, capsys):
    argv = ["mc", "rt-equivalent-8ms", "--controller", "kelly", "--controller",
            "computed_torque", "--episodes", "3", "--seed", "5", "--perturb",
            "theta0_fraction=abs-uniform:0.5:1.0", "--set", "duration=1.2", "--out",
            str(tmp_path / "s"), "--json"]
    assert main(argv) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["n_episodes"] == 3 and s["computed"] == 6
    assert (tmp_path / "s" / "episodes.parquet").is_file()
    assert main(argv) == 0  # resumed: nothing recomputed
    assert json.loads(capsys.readouterr().out)["computed"] == 0


def test_mc_bad_input_is_one_line(tmp_path, capsys):
    for extra in (["--perturb", "nope=uniform:0.1"], ["--perturb", "theta0_fraction=uniform:3"],
                  ["--episodes", "0"]):
        argv = ["mc", "rt-equivalent-8ms", "--controller", "kelly", "--episodes", "2",
                "--out", str(tmp_path / "s"), *extra]
        try:
            rc = main(argv)
        except SystemExit as exc:  # argparse's own refusal (--episodes 0)
            rc = exc.code
        assert rc == 2
        err = capsys.readouterr().err
        assert len([ln for ln in err.splitlines() if ln.strip()]) == 1, err


def test_mc_metric_per_coordinate_and_the_terminal_table(tmp_path, capsys):
    """--metric names a metric (its columns) or a column; the terminal shows each column with
    its unit, per controller the median, per pair the median ratio with its CI beside p;
    a metric that sums m and rad is one line of refusal."""
    base = ["mc", "rt-equivalent-8ms", "--controller", "kelly", "--controller",
            "computed_torque", "--episodes", "3", "--perturb",
            "theta0_fraction=abs-uniform:0.5:1.0", "--set", "duration=1.2", "--out",
            str(tmp_path / "s"), "--quiet"]
    assert main([*base, "--metric", "rms_error_after_1s", "--metric", "rms_effort[u2]"]) == 0
    out = capsys.readouterr().out
    assert "rms_error_after_1s[r] [m]" in out and "rms_error_after_1s[phi] [rad]" in out
    assert "rms_effort[u2] [N m]" in out and "kelly / computed_torque" in out
    assert "median ratio" in out and "Wilcoxon p" in out and "_total" not in out
    s = json.loads((tmp_path / "s" / "summary.json").read_text())
    assert s["metrics"] == ["rms_error_after_1s[r]", "rms_error_after_1s[phi]",
                            "rms_effort[u2]"]
    pr = s["stats"]["pairs"]["kelly - computed_torque"]["rms_error_after_1s[r]"]
    assert pr["n_ratio"] == 3 and pr["median_ratio"] > 0
    assert f"{pr['median_ratio']:.4g}" in out
    assert main([*base, "--metric", "J_e"]) == 2
    err = capsys.readouterr().err
    assert "sums m² + rad²" in err and len(err.strip().splitlines()) == 1


def test_mc_ctrl_c_says_what_was_kept(tmp_path, capsys, monkeypatch):
    """Ctrl-C after two tasks: one line says which rows episodes.parquet kept (exit 130),
    and the rerun computes only the others."""
    import bench.mc.schedulers as schedulers

    class Interrupted(schedulers.Serial):
        def map_unordered(self, fn, tasks):
            for j, r in super().map_unordered(fn, tasks):
                if j == 2:
                    raise KeyboardInterrupt
                yield j, r

    real = schedulers.get_scheduler
    monkeypatch.setattr(schedulers, "get_scheduler", lambda spec, jobs: Interrupted())
    argv = ["mc", "rt-equivalent-8ms", "--controller", "kelly", "--episodes", "4",
            "--set", "duration=0.2", "--metric", "rms_error", "--out", str(tmp_path / "s"),
            "--quiet"]  # a whole-run metric: 0.2 s runs have no t >= 1 s to summarise
    assert main(argv) == 130
    err = capsys.readouterr().err
    kept = [ln for ln in err.splitlines() if "kept" in ln]
    assert len(kept) == 1 and "kept 2 of 4 episode runs" in kept[0], err
    assert "episodes.parquet" in kept[0] and "other 2" in kept[0]
    monkeypatch.setattr(schedulers, "get_scheduler", real)
    assert main([*argv, "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert (s["computed"], s["reused"]) == (2, 2)


def test_mc_metrics_from_the_config_table(tmp_path, capsys):
    cfg = tmp_path / "study.toml"
    cfg.write_text('duration = 0.3\n[mc]\nscenario = "rt-equivalent-8ms"\n'
                   'controllers = ["kelly"]\nepisodes = 2\nmetrics = ["rms_effort"]\n'
                   'out = "s"\n')
    assert main(["mc", "--config", str(cfg), "--quiet", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["metrics"] == ["rms_effort[u1]", "rms_effort[u2]"]
    assert s["units"] == {"rms_effort[u1]": "N", "rms_effort[u2]": "N m"}
    cfg.write_text('[mc]\nmetrics = "rms_effort"\n')
    assert main(["mc", "--config", str(cfg)]) == 2
    err = capsys.readouterr().err.strip()
    assert "[mc] metrics" in err and "a list of metric names" in err and "\n" not in err


def test_a_study_file_runs_one_episode_with_run(tmp_path, capsys):
    """A study's file holds its run keys beside the [mc] table: ``run --config`` reads the
    run keys and leaves the table to ``mc`` (it used to refuse 'mc.episodes' as a run key)."""
    cfg = tmp_path / "study.toml"
    cfg.write_text('duration = 0.3\n[mc]\nscenario = "rt-equivalent-8ms"\nepisodes = 2\n')
    assert main(["run", "rt-equivalent-8ms", "--controller", "kelly", "--config", str(cfg),
                 "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["ran_s"] == pytest.approx(0.3, abs=0.01) and not r["diverged"]
