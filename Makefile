# accmocap — the two commands: `make run` and `make test`. Each bootstraps what it needs.
SHELL := /bin/bash
PY_VERSION_OK := $(shell python3 -c 'import sys; print(int(sys.version_info >= (3, 11)))')
VENV := .venv
PY := $(VENV)/bin/python
HOST ?= 127.0.0.1
PORT ?= 8000
DATA ?= ./data

.PHONY: setup system-deps run test test-py test-web test-e2e bench lint fixtures clean web-build

setup: $(VENV)/.stamp web/node_modules/.stamp node_modules/.stamp .venv-blender/.stamp

$(VENV)/.stamp: pyproject.toml setup.py server/accmocap/decode/_kernels.c
	@test "$(PY_VERSION_OK)" = "1" || { echo "accmocap needs Python >= 3.11 as python3"; exit 1; }
	@test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[dev]'
	@touch $@

# Real Blender (bpy, pinned in requirements-blender.txt) in a venv of its own, for the export
# tests; bpy 4.5 needs CPython 3.11.
.venv-blender/.stamp: requirements-blender.txt
	@test -x .venv-blender/bin/python || python3.11 -m venv .venv-blender || python3 -m venv .venv-blender
	.venv-blender/bin/python -m pip install -q -r requirements-blender.txt
	@touch $@

web/node_modules/.stamp: web/package-lock.json web/package.json
	cd web && npm ci --no-audit --no-fund
	@touch $@

node_modules/.stamp: package-lock.json package.json
	npm ci --no-audit --no-fund
	@touch $@

web/dist/index.html: web/node_modules/.stamp $(shell find web/src web/index.html web/vite.config.ts -type f 2>/dev/null) shared/signal.json shared/decoder.json $(wildcard shared/boards/*.json)
	cd web && npm run build

web-build: web/dist/index.html

run: setup web-build
	$(VENV)/bin/accmocap serve --host $(HOST) --port $(PORT) --data $(DATA)

# Chromium and PostgreSQL: installed with apt when missing and run as root, else named in one line
system-deps:
	@.ci/system-deps

test: system-deps setup web-build test-py test-web test-e2e

test-py: $(VENV)/.stamp
	$(PY) -m pytest -n 2

test-web: web/node_modules/.stamp
	cd web && npm test

test-e2e: system-deps setup web-build
	@if [ -d tests/e2e ] && ls tests/e2e/*.spec.* >/dev/null 2>&1; then npx playwright test -c tests/e2e/playwright.config.ts; else echo "no browser tests yet"; fi

bench: setup
	$(PY) bench/run.py $(BENCH_ARGS)

lint: setup
	$(VENV)/bin/ruff check server tests bench
	cd web && npx tsc --noEmit

fixtures: $(VENV)/.stamp
	$(PY) fixtures/make_fixtures.py
	$(PY) fixtures/make_export.py

clean:
	rm -rf web/dist
