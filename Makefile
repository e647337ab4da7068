# exobench: `make demo` sets up and runs the main job; `make test` sets up and runs the tests.
# Both create .venv, install what is missing (apt packages too, when run as root) and are idempotent.

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
# A CPU build of torch; a plain `torch` requirement would pull a multi-GB CUDA build.
TORCH  ?= torch==2.13.0
APT_PACKAGES := libegl1 libegl-mesa0 libgl1-mesa-dri libopengl0 libosmesa6

.PHONY: demo test lint bench system-deps venv clean

demo: venv
	$(BIN)/exobench generate --suite smoke --preset tiny --out demo/datasets
	$(BIN)/exobench demo --out demo

test: venv
	$(BIN)/python -m pytest -q

lint: venv
	$(BIN)/ruff check exobench tests benchmarks
	$(BIN)/ruff format --check exobench tests benchmarks

bench: venv
	$(BIN)/python benchmarks/bench_distractors.py
	$(BIN)/python benchmarks/bench_generate.py
	$(BIN)/python benchmarks/bench_peer.py
	$(BIN)/python benchmarks/bench_loader.py

system-deps:
	@missing=""; \
	ldconfig -p | grep -q libEGL_mesa.so || missing="$$missing egl"; \
	ldconfig -p | grep -q libOSMesa.so || missing="$$missing osmesa"; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "installing OpenGL libraries ($$missing): $(APT_PACKAGES)"; \
	    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $(APT_PACKAGES)) >/dev/null; \
	  else \
	    echo "missing OpenGL libraries ($$missing); as root run: apt-get install $(APT_PACKAGES)"; \
	  fi; \
	fi

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(MAKE) --no-print-directory system-deps
	$(BIN)/python -m pip install -q "$(TORCH)"
	$(BIN)/python -m pip install -q -e ".[dev]"
	touch $@

venv: $(VENV)/.installed

clean:
	rm -rf $(VENV) demo .pytest_cache
