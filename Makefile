# Every target creates and uses its own virtual environment in .venv.
VENV ?= .venv
PY := $(VENV)/bin/python
export MUJOCO_GL ?= egl

.PHONY: demo policy test test-long test-other-cpu venv videos clean

venv: $(VENV)/.installed

$(VENV)/.installed: setup.cfg pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	# torch pinned first: the CPU build where one is provided, so that the
	# train extra's range does not pull a multi-GB CUDA build.
	$(PY) -m pip install -q torch==2.13.0
	$(PY) -m pip install -q -e '.[test,train,ik,gym,ray]'
	touch $@

# The shipped policy on dynamic re-grasp with the lift test: writes outputs/demo/demo.mp4 and results.json.
demo: venv
	$(PY) -m agents.demo --output outputs/demo

# The recipe (agents/configs/ppo_grasp.yaml) from scratch on four seeds, each
# seed's best.pt evaluated on the reporting seeds: runs/recipe_s<seed>/, docs/recipe/.
# Resumable: run it again and it goes on where it stopped.
# With YCB (default ../shared/ycb) a folder of the YCB meshes, also on them.
YCB ?= ../shared/ycb
policy: venv
	$(PY) -m agents.experiments.recipe --seeds 0 1 2 3 $(if $(wildcard $(YCB)),--ycb-root $(YCB))

# The shipped policy on each of the six scenarios of Table I, with the lift test
# (320x240, 25 fps, seed 0): docs/videos/<scenario>.mp4.
SCENARIOS := static dynamic_5n dynamic_8n close_finger_regrasp shallow_regrasp dynamic_regrasp
videos: venv
	for s in $(SCENARIOS); do \
	  $(PY) -m agents.render --task $$s --policy trained --test lift --width 320 --height 240 \
	    --fps 25 --output docs/videos/$$s.mp4 || exit 1; \
	done

# The test suite on both cores (pytest-xdist), without the tests marked long.
test: venv
	$(PY) -m pytest -q -n 2 --dist worksteal tests

# The test suite as a CPU without AVX2 or FMA would compute it: torch's, MKL's,
# oneDNN's, OpenBLAS's and numba's SIMD paths held to baseline x86-64. Each
# changes the last bits of some results (a policy's forward pass, a matrix
# product), so a test that holds only on one CPU's round-off fails here.
OTHER_CPU := ATEN_CPU_CAPABILITY=default MKL_ENABLE_INSTRUCTIONS=SSE4_2 ONEDNN_MAX_CPU_ISA=SSE41 \
  OPENBLAS_CORETYPE=Nehalem NUMBA_CPU_NAME=generic
test-other-cpu: venv
	env $(OTHER_CPU) $(PY) -m pytest -q -n 2 --dist worksteal tests

# The tests that need minutes of simulation (rates over many trials of the shipped policy).
test-long: venv
	$(PY) -m pytest -q -n 2 --dist worksteal -m long tests

clean:
	rm -rf $(VENV) outputs
