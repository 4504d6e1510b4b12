# Every target creates and uses its own virtual environment in .venv.
VENV ?= .venv
PY := $(VENV)/bin/python
export MUJOCO_GL ?= egl

.PHONY: demo test venv clean

venv: $(VENV)/.installed

$(VENV)/.installed: setup.cfg pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test,ik]'
	touch $@

# Scripted reach-close-lift demo: writes outputs/demo/demo.mp4 and results.json.
demo: venv
	$(PY) -m agents.demo --output outputs/demo

test: venv
	$(PY) -m pytest -q tests

clean:
	rm -rf $(VENV) outputs
