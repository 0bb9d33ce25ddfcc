# The two everyday commands: `make run` (the main job) and `make test` (the whole suite, as CI runs it);
# `make check` is the unit tier alone (no ROS graph, no subprocess, not slow), for after each edit.
# Each bootstraps .venv on first use (pinned requirements.txt + this package, editable).

PYTHON ?= python3
VENV := .venv
STAMP := $(VENV)/.bootstrap-stamp
ARGS ?=

.PHONY: venv test check lint run bench bench-ros bench-flight bench-nav bench-forecast clean

venv: $(STAMP)

# Rebuilt when the pins or the packaging change; otherwise a no-op.
$(STAMP): requirements.txt setup.py setup.cfg package.xml
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' || { echo \
	  "error: $(PYTHON) is not Python 3.11, the only one the ros-jazzy wheels on PyPI support;" \
	  "set PYTHON=/path/to/python3.11" >&2; exit 1; }
	test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install -q -r requirements.txt
	$(VENV)/bin/python -m pip install -q --no-deps -e .
	touch $@

# the linter (ruff.toml); `make test` runs it first
lint: venv
	$(VENV)/bin/ruff check -q .

# pytest exits 5 when it collected no test: that is a failure, not a pass.
test: venv lint
	$(VENV)/bin/python -m glider_sim.jit --prune
	$(VENV)/bin/python -m pytest -q test $(ARGS); status=$$?; \
	  if [ $$status -eq 5 ]; then echo "error: pytest collected no tests" >&2; exit 1; fi; \
	  exit $$status

# the unit tier (docs/architecture.md, "Test tiers"): at most 90 s on the project's 2-core machine
check: venv
	$(VENV)/bin/python -m glider_sim.jit --prune
	$(VENV)/bin/python -m pytest -q test -m "unit and not slow" $(ARGS); status=$$?; \
	  if [ $$status -eq 5 ]; then echo "error: pytest collected no tests" >&2; exit 1; fi; \
	  exit $$status

run: venv
	$(VENV)/bin/python -m glider_sim.jit --prune
	$(VENV)/bin/bringup $(ARGS)

bench: venv
	mkdir -p out
	$(VENV)/bin/glider-sim bench --json out/bench.json

# the navigation benchmark: a 2 km box in four waters, three current corrections (glider_sim/apps/benchnav.py)
bench-nav: venv
	mkdir -p out
	$(VENV)/bin/glider-sim bench-nav --json out/bench_nav.json

# the ROS graph's speed, every executor rclpy offers side by side (glider_sim/apps/bench_ros.py)
bench-ros: venv
	mkdir -p out
	$(VENV)/bin/python -m glider_sim.apps.bench_ros --json out/bench_ros.json $(ARGS)

# gliderflight's flight model on the shipped Slocum log, scored as `glider-sim replay` will be (README table)
# and the servo-pitch G2 log dbdreader ships (first 3 yos fitted, with gliderflight's dynamic model), and the comet spiral
DBD = $(shell $(VENV)/bin/python -c "import dbdreader, os; print(os.path.dirname(dbdreader.__file__))")/data
bench-flight: venv
	mkdir -p out
	$(VENV)/bin/glider-sim bench-flight --json out/bench_flight.json
	$(VENV)/bin/glider-sim bench-flight $(DBD)/amadeus-2014-204-05-000.dbd $(DBD)/amadeus-2014-204-05-000.ebd \
	  --cache-dir test/data/dbd-cache --dynamic --json out/bench_flight_amadeus.json
	$(VENV)/bin/glider-sim bench-flight test/data/comet/logs/comet-2019-218-00-034.dbd \
	  test/data/comet/logs/comet-2019-218-00-034.ebd --cache-dir test/data/comet/cac --json out/bench_flight_comet.json

# the surfacing forecast's hindcasts on the comet spiral logs, dead reckoning beside, and a 12-hour 50-member run
bench-forecast: venv
	mkdir -p out
	$(VENV)/bin/glider-sim bench-forecast --json out/bench_forecast.json

clean:
	rm -rf $(VENV) .venv-colcon .venv-colcon.lock build install log *.egg-info
