# The two commands of the README's quick start: `make demo` and `make test`.
# Each builds its own virtual environment in .venv (once) and installs the project into it.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

# `make ros`: a second environment, .venv-ros, with ROS 2 Jazzy's wheels and the vision_msgs and
# tf2_msgs packages built from the shipped definitions (cmake and a C compiler); `make test-ros`
# runs the tests over real DDS on the loopback only, in a random domain
ROS_VENV ?= .venv-ros
ROS_BIN := $(ROS_VENV)/bin
ROS_STAMP := $(ROS_VENV)/.installed
ROS_DEFINITIONS := $(wildcard src/rgbd_rbf/ros/msg/*/*)
ROS_ENV = ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST RGBD_RBF_ROS_TESTS=required \
	ROS_DOMAIN_ID=$$($(ROS_BIN)/python -c 'import random; print(random.randint(1, 101))')

.PHONY: demo test lint bench clean ros test-ros

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	@# the kernels ahead of time: commands then start without numba (about a minute, once);
	@# without a C compiler they run just in time, with the same results, starting slower
	$(BIN)/rgbd-rbf compile -q || echo "kernels not compiled ahead of time (no C compiler?): commands start slower" >&2
	touch $(STAMP)

# uv installs the ~120 wheels (most of them small ROS packages) with parallel downloads: about
# 40 s where pip takes minutes; it reads the system's certificates (UV_NATIVE_TLS), as pip does.
# The message packages and the compiled kernels are then built side by side.
$(ROS_STAMP): pyproject.toml $(ROS_DEFINITIONS)
	$(PYTHON) -m venv $(ROS_VENV)
	$(ROS_BIN)/python -m pip install --quiet "uv>=0.4"
	UV_NATIVE_TLS=1 $(ROS_BIN)/uv pip install --quiet --python $(ROS_BIN)/python \
		-e ".[ros,ros-build]" "pytest>=8.0"
	$(ROS_BIN)/python -m rgbd_rbf.ros.build_interfaces & build=$$!; \
	$(ROS_BIN)/rgbd-rbf compile -q || echo "kernels not compiled ahead of time (no C compiler?): commands start slower" >&2; \
	wait $$build
	touch $(ROS_STAMP)

ros: $(ROS_STAMP)

test-ros: $(ROS_STAMP)
	$(ROS_ENV) $(ROS_BIN)/python -m pytest -q -p no:cacheprovider tests/ros_live

demo: $(STAMP)
	$(BIN)/rgbd-rbf demo --output demo-output

test: $(STAMP)
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks examples fuzz
	$(BIN)/ruff format --check src tests benchmarks examples fuzz
	$(BIN)/mypy

bench: $(STAMP)
	$(BIN)/python benchmarks/run.py

clean:
	rm -rf $(VENV) $(ROS_VENV) demo-output .pytest_cache .ruff_cache .mypy_cache
