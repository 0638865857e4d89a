# Skydrop: `make demo` runs the system, `make test` runs every test.
# Both install what they need and are idempotent.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
# `make demo VEHICLES=4`: a fleet of simulated vehicles, each at its own home pad.
VEHICLES ?= 1
# The tests also run the training recipes in miniature: PyTorch (the `train` extra) for them only.
TRAIN_STAMP := $(VENV)/.installed-train
WEB    := gcs_web
WEB_SOURCES := $(shell find $(WEB)/src $(WEB)/index.html $(WEB)/vite.config.ts $(WEB)/tsconfig.json -type f 2>/dev/null)

.PHONY: install web demo test test-py test-web lint lint-py lint-web clean

install: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $@

$(TRAIN_STAMP): $(STAMP)
	$(PY) -m pip install --quiet -e '.[dev,train]'
	touch $@

$(WEB)/node_modules/.installed: $(WEB)/package.json $(WEB)/package-lock.json
	cd $(WEB) && npm ci --no-audit --no-fund
	touch $@

$(WEB)/dist/index.html: $(WEB)/node_modules/.installed $(WEB_SOURCES)
	cd $(WEB) && npm run build

web: $(WEB)/dist/index.html

demo: install web
	$(PY) -m scripts.demo --vehicles $(VEHICLES)

test-web: web
	cd $(WEB) && npm test

# Biome: lint (with the import order) and the format check; `npm run format` in gcs_web/ fixes both.
lint-web: $(WEB)/node_modules/.installed
	cd $(WEB) && npm run lint && npm run format:check

# ruff (lint and format check) and mypy (configured in pyproject.toml). With torch
# installed (the train extra) mypy also checks the training code against it.
# `ruff check --fix . && ruff format .` fixes what ruff can.
lint-py: $(TRAIN_STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy

lint: lint-py lint-web

test-py: $(TRAIN_STAMP) web
	$(PY) -m pytest

test: lint test-web test-py

clean:
	rm -rf $(VENV) $(WEB)/node_modules $(WEB)/dist data
