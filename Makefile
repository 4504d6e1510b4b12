# Every target creates and uses its own virtual environment in .venv.
VENV ?= .venv
PY := $(VENV)/bin/python
export MUJOCO_GL ?= egl

.PHONY: demo test venv clean

venv: $(VENV)/.installed

$(VENV)/.installed: setup.cfg pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	# torch pinned first: the CPU build where one is provided, so that the
	# train extra's range does not pull a multi-GB CUDA build.
	$(PY) -m pip install -q torch==2.13.0
	$(PY) -m pip install -q -e '.[test,train,ik,gym,ray]'
	touch $@

# Scripted reach-close-lift demo: writes outputs/demo/demo.mp4 and results.json.
demo: venv
	$(PY) -m agents.demo --output outputs/demo

test: venv
	$(PY) -m pytest -q tests

clean:
	rm -rf $(VENV) outputs
