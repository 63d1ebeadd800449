# motionhub: `make demo` (the main job), `make test` (the test suite), `make lint` (ruff, as CI runs it) and
# `make screenshots` (the README's pictures of the Rerun reports).
# Both create .venv from pyproject.toml when it is missing or older than pyproject.toml.
# The first Python 3.12 that runs: on PATH, or pyenv's 3.12.x (pyenv's shim fails when 3.12 is not its global).
PYTHON ?= $(shell for p in python3.12 $$HOME/.pyenv/versions/3.12.*/bin/python3.12 /usr/local/bin/python3.12 /usr/bin/python3.12; do \
	$$p -c 'import sys; assert sys.version_info[:2] == (3, 12)' >/dev/null 2>&1 && { command -v $$p || echo $$p; } && break; done)
VENV := .venv
STAMP := $(VENV)/.installed

.PHONY: demo test lint bench screenshots clean

$(STAMP): pyproject.toml
	@test -n "$(PYTHON)" || { echo "Python 3.12 not found: install it (pyenv install 3.12) or run make PYTHON=/path/to/python3.12"; exit 1; }
	@test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet --upgrade pip
	$(VENV)/bin/python -m pip install --quiet -e ".[test]"
	@touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/motionhub demo

# The browser tests drive Debian's Chromium (installed here when missing and apt-get can; skipped with the reason if not).
test: $(STAMP)
	@command -v chromium >/dev/null || apt-get install -y --no-install-recommends chromium >/dev/null 2>&1 || \
		echo "chromium could not be installed: the browser tests will be skipped"
	$(VENV)/bin/python -m pytest -q

lint: $(STAMP)
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/ruff check .

bench: $(STAMP)
	$(VENV)/bin/python benchmarks/bench_motion_core.py
	$(VENV)/bin/python benchmarks/bench_dataset_write.py
	$(VENV)/bin/python benchmarks/bench_dataset_build.py --writers fast plain
	$(VENV)/bin/python benchmarks/bench_icub_retarget.py
	$(VENV)/bin/python benchmarks/bench_eval.py
	$(VENV)/bin/python benchmarks/bench_service.py
	$(VENV)/bin/python benchmarks/bench_dogcode.py
	$(VENV)/bin/python benchmarks/bench_mann.py
	$(VENV)/bin/python benchmarks/bench_lifting.py

# The README's pictures: each dataset view and the reports under the store's eval/, rendered by the headless Rerun viewer
# (Debian's xvfb and mesa-vulkan-drivers, installed here when missing). Not part of `make test`.
screenshots: $(STAMP)
	@command -v xvfb-run >/dev/null && test -e /usr/share/vulkan/icd.d/lvp_icd.x86_64.json || \
		apt-get install -y --no-install-recommends xvfb mesa-vulkan-drivers
	$(VENV)/bin/python docs/screenshots.py
	@command -v chromium >/dev/null || apt-get install -y --no-install-recommends chromium
	$(VENV)/bin/python docs/page_screenshots.py

clean:
	rm -rf $(VENV) build *.egg-info
