VENV ?= .venv
PY := $(VENV)/bin/python
export MUJOCO_GL ?= osmesa

.PHONY: setup demo test test-slow bench lint assets

$(VENV)/.installed: pyproject.toml scripts/setup.sh
	bash scripts/setup.sh

setup: $(VENV)/.installed

demo: setup
	$(VENV)/bin/sketch2pose render table --out out/demo

test: setup
	$(PY) -m pytest -q -n 2

test-slow: setup
	$(PY) -m pytest -q -n 2 -m slow

bench: setup
	$(PY) benchmarks/render.py

lint: setup
	$(VENV)/bin/ruff check sketch2pose robot_sim tests benchmarks scripts

assets: setup
	$(PY) scripts/make_assets.py
