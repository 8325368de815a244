# balloonlqr: the two commands of the README, and the environment they share.
#   make book   set up .venv from environment.lock, execute the notebooks, build the HTML book
#   make test   set up .venv, run the unit tests and nbval on the executed notebooks
#   make browser-test   after make book: read every page offline in headless Chromium
PYTHON ?= python3.11
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: book test browser-test venv lock clean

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
	touch $(STAMP)

book: $(STAMP)
	$(BIN)/balloonlqr book

# nbval executes each notebook with its folder as the working directory, and the notebooks
# write their results JSON there: run it on a copy in _build/nbval, so that book/ (tracked)
# is left as it was. The last step checks that the tests changed nothing that git tracks.
NBVAL_DIR := _build/nbval

test: $(STAMP)
	@{ git status --porcelain --untracked-files=all; git diff; } 2>/dev/null | sha256sum > $(VENV)/.status-before
	$(BIN)/python -m pytest tests
	rm -rf $(NBVAL_DIR) && mkdir -p $(NBVAL_DIR) && cp book/*.ipynb $(NBVAL_DIR)/
	$(BIN)/python -m pytest --nbval --nbval-sanitize-with tests/nbval_sanitize.cfg -p no:cacheprovider $(NBVAL_DIR)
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
