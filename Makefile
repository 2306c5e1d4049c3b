# Two commands for users: `make demo` and `make test`. Both set up what is missing first.
PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
PIP_VERSION := 26.3

DEPS_STAMP := $(VENV)/.hopper-deps
MSGS_STAMP := $(VENV)/.hopper-msgs
TF2_STAMP  := $(VENV)/.hopper-tf2-msgs
STEP_LIB   := $(VENV)/lib/hopper/hopper_step_plugin.so
STEP_SRC   := hopper_sim/body/native/hopper_step_plugin.cpp
FLOW_LIB   := $(VENV)/lib/hopper/asm_flow.so
FLOW_SRC   := hopper_asm/native/asm_flow.c
MSG_BUILD  := build/hopper_interfaces_msgs
TF2_SRC    := hopper_interfaces_msgs/upstream/tf2_msgs
TF2_BUILD  := build/tf2_msgs
MSG_SRCS   := $(wildcard hopper_interfaces_msgs/msg/*.msg) \
              hopper_interfaces_msgs/CMakeLists.txt hopper_interfaces_msgs/package.xml

# The ament/rosidl build runs against the venv as its prefix (see README "Setup").
# _ROS_WHEELS_BOOTSTRAP_COMPLETE stops the wheels' re-exec so cmake sees our environment.
ROS_BUILD_ENV := AMENT_PREFIX_PATH=$(CURDIR)/$(VENV) _ROS_WHEELS_BOOTSTRAP_COMPLETE=1 \
                 LD_LIBRARY_PATH=$(CURDIR)/$(VENV)/lib

DEMO_ARGS ?=
TEST_ARGS ?=

.PHONY: setup demo test soak lint clean distclean foxglove-js check-foxglove

setup: $(MSGS_STAMP) $(TF2_STAMP) $(STEP_LIB) $(FLOW_LIB)

$(DEPS_STAMP): requirements.lock pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip==$(PIP_VERSION)
	$(PY) -m pip install -q -r requirements.lock
	@# Our own packages, editable (used in place) with their console scripts in .venv/bin.
	$(PY) -m pip install -q --no-deps --no-build-isolation -e .
	@touch $@

$(MSGS_STAMP): $(DEPS_STAMP) $(MSG_SRCS)
	$(ROS_BUILD_ENV) cmake -S hopper_interfaces_msgs -B $(MSG_BUILD) -Wno-dev \
	  -DCMAKE_PREFIX_PATH=$(CURDIR)/$(VENV) -DCMAKE_INSTALL_PREFIX=$(CURDIR)/$(VENV) \
	  -DPython3_EXECUTABLE=$(CURDIR)/$(PY) -DBUILD_TESTING=OFF > $(VENV)/hopper-msgs-build.log \
	  || { cat $(VENV)/hopper-msgs-build.log; exit 1; }
	$(ROS_BUILD_ENV) cmake --build $(MSG_BUILD) -j2 --target install >> $(VENV)/hopper-msgs-build.log \
	  || { cat $(VENV)/hopper-msgs-build.log; exit 1; }
	$(PY) -c "import hopper_interfaces_msgs.msg"
	@touch $@

# tf2_msgs (/tf, /tf_static) has no wheel on PyPI: rebuilt from its upstream definitions,
# only when no tf2_msgs is importable already (a ROS install's own wins).
$(TF2_STAMP): $(DEPS_STAMP) $(wildcard $(TF2_SRC)/msg/*.msg) $(TF2_SRC)/CMakeLists.txt
	@if $(PY) -c "import tf2_msgs.msg" 2>/dev/null; then echo "tf2_msgs: already importable"; else \
	  $(ROS_BUILD_ENV) cmake -S $(TF2_SRC) -B $(TF2_BUILD) -Wno-dev \
	    -DCMAKE_PREFIX_PATH=$(CURDIR)/$(VENV) -DCMAKE_INSTALL_PREFIX=$(CURDIR)/$(VENV) \
	    -DPython3_EXECUTABLE=$(CURDIR)/$(PY) -DBUILD_TESTING=OFF > $(VENV)/tf2-msgs-build.log \
	  && $(ROS_BUILD_ENV) cmake --build $(TF2_BUILD) -j2 --target install >> $(VENV)/tf2-msgs-build.log \
	  || { cat $(VENV)/tf2-msgs-build.log; exit 1; }; fi
	$(PY) -c "import tf2_msgs.msg"
	@touch $@

# The native physics step: a PyBullet plugin, built against the installed pybullet with
# the plugin headers of its own source distribution (downloaded once into build/).
$(STEP_LIB): $(DEPS_STAMP) $(STEP_SRC) hopper_sim/body/native_step.py
	$(PY) -m hopper_sim.body.native_step_cli build --force --work build/native_step

# The ASM's integrator in C (hopper_asm/native_flow.py): the same bits as its Python.
$(FLOW_LIB): $(DEPS_STAMP) $(FLOW_SRC) hopper_asm/native_flow.py
	$(PY) -m hopper_asm.native_flow_cli build --force

demo: setup
	$(PY) run_demo.py $(DEMO_ARGS)

# Everything but the soaks of many minutes (marker soak); --durations prints the slowest
# tests in every run's output, to keep the suite inside CI's budget.
test: setup foxglove-js
	$(PY) -m pytest -m "not soak" --durations=15 $(TEST_ARGS)

# The soak tests at length: 100 cold starts, 30 recorder kills, a 1700 s trial's memory,
# a 1700 s bag's replay (about 15 min here).
soak: setup
	HOPPER_SOAK_CYCLES=100 HOPPER_SOAK_KILLS=30 $(PY) -m pytest tests/graph/test_soak.py \
		tests/graph/test_replay.py::test_a_long_replay_streams_in_bounded_memory $(TEST_ARGS)

# Foxglove's JavaScript readers for the bag check (tests/foxglove_js, locked by its
# package-lock.json); only where Node.js is installed, as the test says when it is not.
FOXGLOVE_JS := tests/foxglove_js
foxglove-js: $(FOXGLOVE_JS)/node_modules/.hopper-stamp

$(FOXGLOVE_JS)/node_modules/.hopper-stamp: $(FOXGLOVE_JS)/package.json $(FOXGLOVE_JS)/package-lock.json
	@if command -v npm > /dev/null; then \
	  cd $(FOXGLOVE_JS) && npm ci --no-audit --no-fund --loglevel=error && touch node_modules/.hopper-stamp; \
	else echo "npm not found: the Foxglove JavaScript bag check will be skipped"; fi

# A short recorded trial read back by Foxglove's own JavaScript libraries.
check-foxglove: setup foxglove-js
	$(PY) -m pytest tests/graph/test_viewing.py -k javascript $(TEST_ARGS)

lint: setup
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .

clean:
	rm -rf build .pytest_cache .ruff_cache $(FOXGLOVE_JS)/node_modules

distclean: clean
	rm -rf $(VENV)
