# `make demo` and `make test` set up .venv when it is missing, install pintrack into it, and run.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/pintrack demo --out demo_out

lint: $(STAMP)
	$(BIN)/ruff check pintrack tests examples
	$(BIN)/mypy

test: $(STAMP) lint
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/pintrack bench --frames 90 --repeats 3 --mocap ../shared/data/mocap

clean:
	rm -rf $(VENV) demo_out
