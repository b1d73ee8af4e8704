# renderlab: `make help` lists the targets.
SHELL := /bin/bash
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
CONFIGS := $(wildcard configs/*.yaml)

.DEFAULT_GOAL := help

help: ## list the targets
	@grep -E '^[a-zA-Z_-]+:.*## ' $(MAKEFILE_LIST) | \
	  awk -F':.*## ' '{printf "  make %-17s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml requirements.lock
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -r requirements.lock
	$(PY) -m pip install -q --no-deps -e .
	@# First start in the venv makes karellen-llvm-core's libLLVM.so symlinks (Mitsuba's fast variant).
	$(PY) -c "import renderlab"
	$(PY) -m renderlab._warmup
	touch $(STAMP)

venv: $(STAMP) ## create .venv with pinned dependencies and renderlab installed editable

render: $(STAMP) ## render every scene in configs/ into out/<name>/
	$(VENV)/bin/renderlab render $(CONFIGS)

experiments: $(STAMP) ## run and score (--compare) every sweep in configs/experiments/ into out/<name>/<point-id>/
	@for f in configs/experiments/*.yaml; do $(VENV)/bin/renderlab sweep $$f --compare || exit 1; done

validate: $(STAMP) ## validate every scene in configs/
	$(VENV)/bin/renderlab validate $(CONFIGS)

docs: $(STAMP) ## regenerate docs/scene-format.md from the schema and the method registries
	$(PY) -m renderlab.config.docs

test: $(STAMP) ## run the test suite, one process per core (large cases and full-strength properties: make stress)
	$(PY) -m pytest -q -n auto --dist loadfile --durations=15

bench: $(STAMP) ## frame time per method, llvmpipe in the same run, scaling, peak memory -> bench/results.json (BENCH_QUICK=1: short)
	$(PY) -m benchmarks.frame_time

bench-methods: $(STAMP) ## time every registered visible-surface method against the depth buffer, same run
	$(PY) -m benchmarks.visibility_methods

bench-fast-phong: $(STAMP) ## fast Phong vs Phong: time and error by subdivision level (bench/fast_phong.json)
	$(PY) -m benchmarks.fast_phong

bench-shadows: $(STAMP) ## shadow rays and shadow maps against the unshadowed render by light count, ambient occlusion by rays (bench/shadows.json)
	$(PY) -m benchmarks.shadows

bench-area-exact: $(STAMP) ## area lights, sampling exact vs grid: time and error by N against the closed form (bench/area_light_exact.json)
	$(PY) -m benchmarks.area_light_exact
bench-lights: $(STAMP) ; $(PY) -m benchmarks.light_count ## shading time by point-light count (0 1 2 4 16 64), cost per added light against the first light's (bench/light_count.json)

references: $(STAMP) ## render (or confirm cached) Mitsuba references for configs/
	@for f in $(CONFIGS); do $(VENV)/bin/renderlab reference $$f || exit 1; done

stress: $(STAMP) ## numerical stress cases at full strength and their measurements, then every property at its full count and the large cases
	STRESS=1 STRESS_EXAMPLES=$(or $(STRESS_EXAMPLES),200) $(PY) -m pytest -q -p no:cacheprovider tests/stress
	STRESS=1 $(PY) -m pytest -q -p no:cacheprovider -n auto --dist loadfile -m "slow or hypothesis" tests --ignore=tests/stress

fuzz: $(STAMP) ## fuzz validate + render with thousands of valid and mutated scenes (FUZZ_EXAMPLES=3000)
	$(PY) -m tests.test_scene_fuzz --examples $(or $(FUZZ_EXAMPLES),3000)

report: $(STAMP) ## run configs/ and configs/experiments/, measure Mitsuba's curve, print each sweep's equal-error table, write reports/
	$(VENV)/bin/renderlab report configs/ configs/experiments/ --out reports

check: $(STAMP) ## run configs/ and exit 1 when any expect: gate fails (reports/check/)
	$(VENV)/bin/renderlab report configs --check --out reports/check --no-mitsuba-curve

explain: $(STAMP) ## figures of the algorithms at work: make explain SCENE=configs/coloured-lights.yaml [METHOD=scanline]
	$(VENV)/bin/renderlab explain $(or $(SCENE),configs/coloured-lights.yaml) $(if $(METHOD),render.visibility=$(METHOD))

lab: $(STAMP) ## the lab page on http://127.0.0.1:8765/ for the scenes in configs/ (Ctrl-C stops it)
	$(VENV)/bin/renderlab lab configs/

clean: ## remove out/ (keeps .venv and references/)
	rm -rf out

.PHONY: help venv render experiments validate docs test bench bench-methods bench-fast-phong bench-shadows bench-area-exact references stress fuzz report check explain lab clean
