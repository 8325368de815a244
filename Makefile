# balloonlqr: the two commands of the README, and the environment they share.
#   make book   set up .venv from environment.lock, execute the notebooks, build the HTML book
#   make test   set up .venv, run nbval on the executed notebooks, the unit tests and the doctests
#   make browser-test   after make book: read every page offline in headless Chromium
#   make lab    open the chapter notebooks in JupyterLab with the project's kernel
PYTHON ?= python3.11
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: book test browser-test venv lab lock clean

venv: $(STAMP)

# The venv is rebuilt whenever environment.lock or pyproject.toml changes.
$(STAMP): environment.lock pyproject.toml
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "error: $(PYTHON) not found (CPython 3.11 is required; set PYTHON=...)"; exit 1; }
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' || { echo "error: $(PYTHON) is not CPython 3.11"; exit 1; }
	rm -rf $(VENV)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --require-hashes --no-deps -r environment.lock
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	$(BIN)/python -m pip check
	$(BIN)/python -m ipykernel install --sys-prefix --name python3 --display-name "Python 3 (balloonlqr)" > /dev/null
	touch $(STAMP)

# Open the chapters in JupyterLab with the project's kernel (the venv's python3, which the notebooks name).
# Run All writes each results file into runs/notebooks/, which git ignores.
lab: $(STAMP)
	JUPYTER_PREFER_ENV_PATH=1 $(BIN)/jupyter lab --ServerApp.root_dir=notebooks

book: $(STAMP)
	$(BIN)/balloonlqr book

# make test runs each chapter twice, on both cores, and every test reuses those two executions.
# The two cores each run a pipeline, with no barrier between them:
#   core 1: nbval on a copy of book/ in _build/nbval (nbval executes each committed notebook with
#           that folder as its working directory and compares every output; the notebooks leave
#           their fresh <stem>.json there); then pytest tests (all but TESTS_A), told where the two
#           executions are (BALLOONLQR_TEST_FRESH, _PERTURBED: see tests/conftest.py; without them,
#           pytest tests executes the chapters itself); the first test that reads the perturbed
#           execution waits for it to end (its exit-status file, BALLOONLQR_TEST_PERTURBED_RC);
#   core 2: the round-off check's perturbed execution of every chapter
#           (balloonlqr verify --perturb 1e-12 --out _build/perturbed; its log in
#           _build/perturbed.log, its exit status in _build/perturbed.rc), then the docstring
#           examples of model/, design/ and sim/ (pytest --doctest-modules) and TESTS_A, which use
#           neither execution (their log in _build/tests-a.log).
# Each pipeline has one core, so numba and BLAS run one thread each (a second would only contend
# for the core the other pipeline uses).
# Every step runs even when an earlier one failed, and make test fails if any did.  The timeouts
# given to nbval only guard against a hang (1 h); the tests wait for the perturbed execution by
# its exit-status file, however long it takes.  The last step checks that the tests changed
# nothing that git tracks (book/ stays as it was).
NBVAL_DIR     := _build/nbval
PERTURBED_DIR := _build/perturbed
HANG_GUARD_S  := 3600
# The unit tests that need neither execution, run on core 2 (with the doctests); the rest on core 1.
TESTS_A       := tests/test_simulate.py tests/test_montecarlo.py tests/test_stability.py tests/test_claims.py \
                 tests/test_dynamics.py tests/test_edges.py

test: $(STAMP)
	@{ git status --porcelain --untracked-files=all; git diff; } 2>/dev/null | sha256sum > $(VENV)/.status-before
	rm -rf $(NBVAL_DIR) $(PERTURBED_DIR) _build/perturbed.rc && mkdir -p $(NBVAL_DIR) && cp book/*.ipynb $(NBVAL_DIR)/
	@rc=0; \
	export BALLOONLQR_TEST_FRESH=$(NBVAL_DIR) BALLOONLQR_TEST_PERTURBED=$(PERTURBED_DIR) \
	       BALLOONLQR_TEST_PERTURBED_RC=_build/perturbed.rc; \
	export NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1; \
	{ $(BIN)/balloonlqr verify --perturb 1e-12 --out $(PERTURBED_DIR) > _build/perturbed.log 2>&1; \
	  echo $$? > _build/perturbed.rc; r=0; \
	  $(BIN)/python -m pytest --doctest-modules -p no:cacheprovider balloonlqr/model balloonlqr/design \
	    balloonlqr/sim || r=1; $(BIN)/python -m pytest $(TESTS_A) || r=1; exit $$r; } > _build/tests-a.log 2>&1 & \
	second=$$!; export BALLOONLQR_TEST_PERTURBED_PID=$$second; \
	$(BIN)/python -m pytest --nbval --nbval-sanitize-with tests/nbval_sanitize.cfg -p no:cacheprovider \
	    --nbval-cell-timeout $(HANG_GUARD_S) --nbval-kernel-startup-timeout $(HANG_GUARD_S) $(NBVAL_DIR) || rc=1; \
	$(BIN)/python -m pytest tests $(foreach f,$(TESTS_A),--ignore=$(f)) || rc=1; \
	while [ ! -s _build/perturbed.rc ] && kill -0 $$second 2>/dev/null; do sleep 1; done; \
	prc=$$(cat _build/perturbed.rc 2>/dev/null || echo 99); tail -n 3 _build/perturbed.log; \
	test $$prc -le 1 || rc=1; \
	wait $$second || rc=1; cat _build/tests-a.log; exit $$rc
	@{ git status --porcelain --untracked-files=all; git diff; } 2>/dev/null | sha256sum > $(VENV)/.status-after
	@cmp -s $(VENV)/.status-before $(VENV)/.status-after || { echo "error: make test changed files in the tree:"; \
	    git status --short; exit 1; }

# Open every page of the built book in headless Chromium (Debian's chromium package), offline.
browser-test: $(STAMP)
	@test -f _build/html/index.html || { echo "error: no built book; run 'make book' first"; exit 1; }
	@command -v chromium >/dev/null 2>&1 || { echo "error: chromium not found; apt-get install chromium"; exit 1; }
	rm -rf _build/screenshots
	$(BIN)/python -m pytest -p no:cacheprovider browser_tests

# Regenerate environment.lock from requirements.in, from the package index that pip and uv are
# configured to use (their defaults; no index is named here).
lock:
	rm -rf .lockvenv && $(PYTHON) -m venv .lockvenv && .lockvenv/bin/python -m pip install --quiet uv
	.lockvenv/bin/uv pip compile requirements.in --generate-hashes --no-header \
	    --python-version 3.11 --python-platform x86_64-unknown-linux-gnu -o environment.lock
	rm -rf .lockvenv

clean:
	rm -rf _build runs
