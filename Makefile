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

test: $(STAMP)
	$(BIN)/python -m pytest tests
	$(BIN)/python -m pytest --nbval --nbval-sanitize-with tests/nbval_sanitize.cfg -p no:cacheprovider book

# Open every page of the built book in headless Chromium (Debian's chromium package), offline.
browser-test: $(STAMP)
	@test -f _build/html/index.html || { echo "error: no built book; run 'make book' first"; exit 1; }
	@command -v chromium >/dev/null 2>&1 || { echo "error: chromium not found; apt-get install chromium"; exit 1; }
	rm -rf _build/screenshots
	$(BIN)/python -m pytest -p no:cacheprovider browser_tests

# Regenerate environment.lock from requirements.in (needs network access to PyPI).
lock:
	rm -rf .lockvenv && $(PYTHON) -m venv .lockvenv && .lockvenv/bin/python -m pip install --quiet uv
	.lockvenv/bin/uv pip compile requirements.in --generate-hashes --no-header \
	    --python-version 3.11 --python-platform x86_64-unknown-linux-gnu \
	    --index-url https://pypi.org/simple -o environment.lock
	rm -rf .lockvenv

clean:
	rm -rf _build runs
