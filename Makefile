# The two set-up commands of the README: `make demo` and `make test`.
# Each creates .venv when missing and installs the package with its test extra.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-fast lint bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	MPLBACKEND=Agg $(BIN)/tsdesign design synthesis/f16_mrc_hinf.toml --out reports/f16

# two workers, each test file on one of them (a file's module fixtures are built once)
test: $(STAMP)
	$(BIN)/ruff check tsdesign tests bench examples
	MPLBACKEND=Agg $(BIN)/python -m pytest -n 2 --dist loadfile

test-fast: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m pytest -m "not slow"

lint: $(STAMP)
	$(BIN)/ruff check tsdesign tests bench examples

bench: $(STAMP)
	@for f in bench/*.py; do echo "# $$f"; $(BIN)/python $$f || exit 1; done

clean:
	rm -rf $(VENV) reports build dist
