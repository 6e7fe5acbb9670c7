VENV ?= .venv
PY := $(VENV)/bin/python
export MUJOCO_GL ?= osmesa

.PHONY: setup demo test test-slow bench fuzz lint assets

$(VENV)/.installed: pyproject.toml scripts/setup.sh
	bash scripts/setup.sh

setup: $(VENV)/.installed

demo: setup
	$(VENV)/bin/sketch2pose demo table --out out/demo

test: setup
	$(PY) -m pytest -q -n 2 tests notebooks --nbmake

test-slow: setup
	$(PY) -m pytest -q -n 2 -m slow

bench: setup
	$(PY) benchmarks/render.py
	$(PY) benchmarks/env.py
	$(PY) benchmarks/ik.py
	$(PY) benchmarks/solve.py --baseline 6a97d62
	$(PY) benchmarks/solve.py --turn 30 --methods refine agent+refine --out results/solve_turn30.json
	$(PY) benchmarks/solve.py --methods refine --assemblies heavy --out results/solve_heavy.json
	$(PY) benchmarks/stop_test.py
	$(PY) benchmarks/lookahead.py --strict
	$(PY) benchmarks/fine_stage.py
	$(PY) benchmarks/real_inputs.py
	$(PY) benchmarks/hard.py
	$(PY) benchmarks/freecad_pairs.py --formats stl --perturb
	$(PY) benchmarks/scale.py
	$(PY) benchmarks/cluster.py
	$(PY) benchmarks/exports.py
	$(PY) benchmarks/manuals.py
	$(PY) benchmarks/cost_growth.py
	$(PY) benchmarks/sheets.py

fuzz: setup
	$(PY) benchmarks/fuzz.py --cases 2000

lint: setup
	$(VENV)/bin/ruff check sketch2pose robot_sim tests benchmarks scripts
	$(VENV)/bin/ruff format --check sketch2pose robot_sim tests benchmarks scripts

assets: setup
	$(PY) scripts/make_assets.py
