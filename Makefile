# railcosim: the two quick-start commands are `make demo` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
FMU_DIR := build/fmus
FMU_SOURCES := $(shell find fmus -name '*.py' -o -name '*.toml' -o -name '*.prw' -o -name '*.prr' 2>/dev/null)
FMU_STAMP := $(FMU_DIR)/.built-stamp

.PHONY: all install build validate demo test test-all lint bench clean

all: build

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev,libcosim]'
	touch $(STAMP)

install: $(STAMP)

$(FMU_STAMP): $(STAMP) $(FMU_SOURCES)
	$(BIN)/railcosim build --out $(FMU_DIR)
	touch $(FMU_STAMP)

build: $(FMU_STAMP)

validate: build
	$(BIN)/railcosim validate

demo: build
	$(BIN)/railcosim demo

lint: install
	$(BIN)/ruff check .

test: build lint
	$(BIN)/python -m pytest -q -m "not slow"

test-all: build lint
	$(BIN)/python -m pytest -q

bench: build
	@for b in benchmarks/bench_*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

clean:
	rm -rf build results .pytest_cache .ruff_cache
