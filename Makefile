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

# make test executes each chapter once, and that one execution is nbval's and the round-off check's:
# nbval runs every committed notebook of a copy of book/ in _build/nbval with every default plant value
# moved by a relative ±1e-12 (BALLOONLQR_PERTURB, which its kernels inherit), so the outputs it compares
# are those of a plant whose round-off differs, and the results files the notebooks leave there are
# judged by verify's tolerances (tests/test_roundoff.py, test_verify.py; see tests/conftest.py).
# The chapters are split between the two cores, each a pipeline with no barrier between them:
#   core 1: nbval on NB_CORE1, then pytest tests (all but TESTS_A), told where the execution is
#           (BALLOONLQR_TEST_FRESH = BALLOONLQR_TEST_PERTURBED = _build/nbval); the first test that
#           reads it waits for core 2's chapters (their exit-status file, _build/nbval2.rc);
#   core 2: nbval on NB_CORE2 (its log in _build/nbval2.log), then the docstring examples of model/,
#           design/ and sim/ (pytest --doctest-modules) and TESTS_A, which need no execution (their
#           log in _build/tests-a.log).
# Each pipeline has one core, so numba and BLAS run one thread each (a second would only contend
# for the core the other pipeline uses).
# Every step runs even when an earlier one failed, and make test fails if any did.  The timeouts
# given to nbval only guard against a hang (1 h); the tests wait for core 2's chapters by their
# exit-status file, however long they take.  The last step checks that the tests changed nothing
# that git tracks (book/ stays as it was).
NBVAL_DIR     := _build/nbval
PERTURBATION  := 1e-12
HANG_GUARD_S  := 3600
# The chapters of each core, balanced by their single-thread run times (06 about 100 s, 08 about 100 s,
# 07 about 75 s, 04 45 s, the others 3-35 s; nbval took 152 s and 168 s on the two cores, 25 December 2026).
NB_CORE1      := 06_pointing_accuracy 04_singular_values 09_explore 05_time_responses 00_summary \
                 11_reproducing 10_errata
NB_CORE2      := 08_pointing_design 07_monte_carlo 01_dynamics 03_lqr_synthesis 02_state_spaces
NBVAL         := -m pytest --nbval --nbval-sanitize-with tests/nbval_sanitize.cfg -p no:cacheprovider \
                 --nbval-cell-timeout $(HANG_GUARD_S) --nbval-kernel-startup-timeout $(HANG_GUARD_S)
# The unit tests that need no execution, run on core 2 (with the doctests); the rest on core 1.
TESTS_A       := tests/test_simulate.py tests/test_montecarlo.py tests/test_stability.py tests/test_claims.py \
                 tests/test_dynamics.py tests/test_edges.py

test: $(STAMP)
	@{ git status --porcelain --untracked-files=all; git diff; } 2>/dev/null | sha256sum > $(VENV)/.status-before
	@test "$$(ls book/*.ipynb | wc -l)" -eq "$(words $(NB_CORE1) $(NB_CORE2))" || \
	    { echo "error: book/ holds notebooks that NB_CORE1 and NB_CORE2 do not name"; exit 1; }
	rm -rf $(NBVAL_DIR) _build/nbval2.rc && mkdir -p $(NBVAL_DIR) && cp book/*.ipynb $(NBVAL_DIR)/
	@rc=0; \
	export BALLOONLQR_TEST_FRESH=$(NBVAL_DIR) BALLOONLQR_TEST_PERTURBED=$(NBVAL_DIR) \
	       BALLOONLQR_TEST_FRESH_RC=_build/nbval2.rc BALLOONLQR_TEST_PERTURBED_RC=_build/nbval2.rc; \
	export NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1; \
	{ BALLOONLQR_PERTURB=$(PERTURBATION) $(BIN)/python $(NBVAL) $(foreach n,$(NB_CORE2),$(NBVAL_DIR)/$(n).ipynb) \
	    > _build/nbval2.log 2>&1; echo $$? > _build/nbval2.rc; r=0; \
	  $(BIN)/python -m pytest --doctest-modules -p no:cacheprovider balloonlqr/model balloonlqr/design \
	    balloonlqr/sim || r=1; $(BIN)/python -m pytest $(TESTS_A) || r=1; exit $$r; } > _build/tests-a.log 2>&1 & \
	second=$$!; export BALLOONLQR_TEST_FRESH_PID=$$second BALLOONLQR_TEST_PERTURBED_PID=$$second; \
	BALLOONLQR_PERTURB=$(PERTURBATION) $(BIN)/python $(NBVAL) $(foreach n,$(NB_CORE1),$(NBVAL_DIR)/$(n).ipynb) || rc=1; \
	$(BIN)/python -m pytest tests $(foreach f,$(TESTS_A),--ignore=$(f)) || rc=1; \
	while [ ! -s _build/nbval2.rc ] && kill -0 $$second 2>/dev/null; do sleep 1; done; \
	nrc=$$(cat _build/nbval2.rc 2>/dev/null || echo 99); echo "nbval on core 2 ($(NB_CORE2)):"; \
	tail -n 3 _build/nbval2.log; test $$nrc -eq 0 || rc=1; \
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
