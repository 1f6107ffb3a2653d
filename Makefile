# bikeid — one entry point for building, testing and benchmarking.
#   make book   create .venv if missing, execute every notebook, write book/_build/html
#   make test   create .venv if missing, unit tests + doctests + every notebook via nbmake,
#               then render the executed notebooks into the book, build the book again without
#               measured data (only the pages that need data are executed), and check the HTML
#   make env    install the pinned environment (environment.lock, hash-checked) into .venv
#   make lock   regenerate environment.lock from pyproject.toml
#   make data   download the measured runs other than 105 (needs internet; never run in CI)
#   make bench  print timings of the numerical kernels
#   make wheel  build dist/bikeid-<version>-py3-none-any.whl (the package with run 105 as package data)
SHELL := /bin/bash
.SHELLFLAGS := -eo pipefail -c
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# pytest workers of make test (pytest-xdist): "auto" is one per core
TEST_JOBS ?= auto
# small matrices: BLAS threads only add jitter on 2 cores (and keep numbers bit-reproducible)
export OPENBLAS_NUM_THREADS ?= 1
export OMP_NUM_THREADS ?= 1
export MKL_NUM_THREADS ?= 1

.PHONY: all env lock notebooks test unit nbtest book book-render book-nodata check-html data bench wheel clean

all: test

$(STAMP): environment.lock pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --require-hashes -r environment.lock
	# the distribution was named bikeid_core before it became bikeid: drop the old editable install
	$(PY) -m pip uninstall --quiet --yes bikeid_core 2>/dev/null || true
	$(PY) -m pip install --quiet --no-deps --no-build-isolation -e .
	touch $(STAMP)

env: $(STAMP)

lock:
	test -x .venv-lock/bin/uv || ($(PYTHON) -m venv .venv-lock && .venv-lock/bin/pip install --quiet uv)
	.venv-lock/bin/uv pip compile pyproject.toml --extra book --extra test --extra interactive --extra dask \
		--generate-hashes --python-version 3.11 -o environment.lock

# jupytext copies of the MyST notebooks, for nbmake (gitignored folder _nb/)
notebooks: $(STAMP)
	rm -rf _nb/notebooks
	$(PY) scripts/build_book.py ipynb

# unit tests, doctests and the notebooks (executed in place by nbmake) on TEST_JOBS pytest
# workers (pytest-xdist; default one per core), then the tests of the results they wrote;
# meanwhile, in the background, the pages that need measured data are executed without it
# (_nb/nodata, for book-nodata; its log in _nb/nodata-execute.log)
nbtest: notebooks
	$(PY) scripts/build_book.py nodata-execute > _nb/nodata-execute.log 2>&1 & nodata=$$!; \
	trap 'kill $$nodata 2>/dev/null || true' EXIT; \
	$(VENV)/bin/pytest -n $(TEST_JOBS) --dist worksteal -m "not book and not results" \
		--doctest-modules bikeid_core --nbmake --nbmake-timeout=900 --overwrite \
		_nb/notebooks tests; \
	BIKEID_REQUIRE_RESULTS=1 $(VENV)/bin/pytest -m results tests; \
	wait $$nodata || { cat _nb/nodata-execute.log; exit 1; }

book-render: $(STAMP)
	$(PY) scripts/build_book.py render

# the book as a reader without the measured runs sees it (_nb/nodata/build/html): the render
# build again, incrementally, with the data pages swapped for their no-data executions
book-nodata: $(STAMP)
	$(PY) scripts/build_book.py nodata

check-html: $(STAMP)
	$(VENV)/bin/pytest -m book tests/book/test_book_html.py

test: export BIKEID_REQUIRE_NODATA = 1
test: nbtest book-render book-nodata check-html

book: $(STAMP)
	$(PY) scripts/build_book.py execute

data: $(STAMP)
	$(PY) -m bikeid_core.data.fetch

bench: $(STAMP)
	$(PY) scripts/bench.py

# the wheel, built offline from the checkout (a fresh build/ folder: setuptools would otherwise
# reuse files of build/lib that are no longer in the source)
wheel: $(STAMP)
	rm -rf build
	cp data/00105.mat bikeid_core/data/shipped/00105.mat   # package data of the wheel (gitignored copy)
	$(PY) -m pip wheel --quiet --no-deps --no-build-isolation -w dist .
	@ls dist/bikeid-*.whl

clean:
	rm -rf _nb book/_build results .pytest_cache build dist
