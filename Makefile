# `make run` and `make test` build ./.venv from nothing (see scripts/setup.sh), then do their job.
VENV ?= .venv
STAMP := $(VENV)/.vmpc-installed
export MUJOCO_GL ?= egl

.PHONY: run test unit lint bench setup clean

$(STAMP): pyproject.toml plugins/vmpc-example/pyproject.toml scripts/setup.sh
	VENV=$(VENV) bash scripts/setup.sh
	touch $(STAMP)

setup: $(STAMP)

# One episode (vmpc run plans it eager: compiling would cost more than it saves; see predictor.compile)
run: $(STAMP)
	$(VENV)/bin/vmpc run recipes/sna_expdist.yaml

test: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/pytest

unit: $(STAMP)
	$(VENV)/bin/pytest -m "not integration"

lint: $(STAMP)
	$(VENV)/bin/ruff check .

bench: $(STAMP)
	$(VENV)/bin/python benchmarks/bench_cem.py

clean:
	rm -rf $(VENV) build *.egg-info
