# The two commands of the README. Each sets the workspace up on first use
# (scripts/setup.sh: .venv, ROS 2 Jazzy, colcon build) and skips that when nothing changed.
.PHONY: demo test lint setup clean

DEMO_OUT ?= demo_out
PYTEST_ARGS ?=

setup:
	@bash scripts/setup.sh

demo: setup
	@scripts/env.sh python -m paddy_bringup.demo --out $(DEMO_OUT)

test: setup
	@scripts/env.sh python -m pytest tests $(PYTEST_ARGS)

lint: setup
	@scripts/env.sh ruff check src tests paddy_*

clean:
	rm -rf build install log .venv $(DEMO_OUT)
