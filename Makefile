# adaptive-bench: every target installs what it needs into .venv first.
PY      ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed
# the tested versions of every package installed (make lock renews them)
CONSTRAINTS := constraints.txt
JOBS    ?= 2
OUT     ?= results

.PHONY: install lock bench bench-mc test test-quick fuzz perf lint video clean

install: $(STAMP)

$(STAMP): pyproject.toml $(CONSTRAINTS)
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c $(CONSTRAINTS) -e '.[dev,arms]'
	touch $(STAMP)

# newer versions: resolve pyproject.toml afresh in a scratch venv (no constraints) and pin
# what it installed; then `make test` and `make bench` (.venv reinstalls) before committing
lock:
	set -e; d=$$(mktemp -d); trap 'rm -rf "$$d"' EXIT; \
	$(PY) -m venv "$$d"; \
	"$$d/bin/python" -m pip install --quiet --upgrade pip; \
	"$$d/bin/python" -m pip install --quiet -e '.[dev,arms]'; \
	grep '^#' $(CONSTRAINTS) | grep -v '^# locked ' > "$$d/lock"; \
	"$$d/bin/python" -c 'import platform as p, datetime as t; print("# locked", t.date.today(), "with", p.python_implementation(), p.python_version(), p.system(), p.machine())' >> "$$d/lock"; \
	"$$d/bin/python" -m pip freeze --exclude-editable >> "$$d/lock"; \
	mv "$$d/lock" $(CONSTRAINTS)

# the benchmark's numbers, figures and report; no videos (nothing in the report reads them,
# and two arm videos cost about a minute of rendering): `make video` renders them when asked
bench: $(STAMP)
	$(BIN)/python -m bench suite --jobs $(JOBS) --out $(OUT)
	@# the whole leaderboard (every robot and condition) at make bench size, both gain policies,
	@# its chapter into the report (N = 2, 4 tuning trials and 2-s episodes keep it under a
	@# fifth of make bench: 16 %, docs/leaderboard.md)
	$(BIN)/python -m bench leaderboard --episodes 2 --tune-trials 4 --duration 2 --jobs $(JOBS) --out $(OUT)/leaderboard --report $(OUT) --quiet

# the whole benchmark with the claims' robustness study at full size (N = 200 perturbed
# episodes per run; the finished episodes of `make bench` are reused)
bench-mc: $(STAMP)
	$(BIN)/python -m bench suite --jobs $(JOBS) --out $(OUT) --mc 200
	@# the leaderboard at N = 32 paired episodes per cell, every cell, both gain policies
	@# (16 tuning trials per law and robot; docs/leaderboard.md), its chapter into the report
	$(BIN)/python -m bench leaderboard --episodes 32 --tune-trials 16 --jobs $(JOBS) --out $(OUT)/leaderboard-mc --report $(OUT) --quiet

# the tests on $(JOBS) worker processes (pytest-xdist), one test file per worker at a time so that a
# file's module fixtures run once; TEST_JOBS=0 runs them in this process
TEST_JOBS ?= $(JOBS)
test: $(STAMP)
	$(BIN)/python -m pytest -q -n $(TEST_JOBS) --dist loadfile

# a curated few (under a minute on 2 loaded cores): the layers, the docs and the tutorial, the
# results API, chapter 3's laws and loop, the metrics, the help; `make test` runs everything
QUICK := tests/test_architecture.py tests/test_docs_paths.py tests/test_docs_metrics.py \
	tests/test_docs_tutorial.py tests/test_results_tables.py tests/test_results_tidy.py \
	tests/test_results_key.py tests/test_controllers_rt_robot.py tests/test_sim_loop_rt_robot.py \
	tests/test_evaluation_metrics.py tests/test_reporting_text.py tests/test_cli_help.py

test-quick: $(STAMP)
	$(BIN)/python -m pytest -q $(QUICK)

fuzz: $(STAMP)
	FUZZ_EXAMPLES=3000 $(BIN)/python -m pytest -q tests/test_fuzz.py tests/test_fuzz_surfaces.py

perf: $(STAMP)
	$(BIN)/python -m bench perf

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/mypy benchcore dynamics controllers bench

video: $(STAMP)
	MUJOCO_GL=egl $(BIN)/python -m bench video rt-motor --controller kelly --compare slotine_li --out $(OUT)/videos/rt-motor.mp4
	MUJOCO_GL=egl $(BIN)/python -m bench video xy-sim --controller kelly --compare slotine_li --out $(OUT)/videos/xy-sim.mp4
	MUJOCO_GL=egl $(BIN)/python -m bench video xy-exp-flex-circle --controller kelly --compare slotine_li --out $(OUT)/videos/xy-exp-flex-circle.mp4
	MUJOCO_GL=egl $(BIN)/python -m bench video puma-payload --controller kelly --compare slotine_li --out $(OUT)/videos/puma-payload.mp4
	MUJOCO_GL=egl $(BIN)/python -m bench video panda-payload --controller kelly --compare slotine_li --out $(OUT)/videos/panda-payload.mp4

clean:
	rm -rf $(OUT) .pytest_cache .ruff_cache .mypy_cache
