# cylplan: two commands for a fresh machine — `make lab` (the notebooks) and `make test` (every test).
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.cylplan-installed
ROOT_FLAG := $(shell [ "$$(id -u)" = "0" ] && echo --allow-root)
PORT ?= 8888
# With a C compiler the install compiles the planner (setup.py), and `make test` checks that it did.
HAVE_CC := $(shell command -v cc >/dev/null 2>&1 && echo 1 || echo 0)

.PHONY: classroom classroom-reset lab test test-fast test-loaded bench sizing demo generate screens assignments clean

# setup.py compiles these with mypyc: an edit reinstalls, so `make test` tests the compiled planner.
COMPILED_SOURCES := $(addprefix cylplan/,$(addsuffix .py,_kinematics arm collision budget virtual_goal bridge reachability run_state corrected_step paper_step \
  escapes postpass planner))

# The served Lab's settings (overrides.json): widget state is saved with the notebook, so a notebook
# reopened the next day shows its explorers; no news toast over the page. The Hub image and Binder's
# postBuild install the same file.
LAB_SETTINGS := $(VENV)/share/jupyter/lab/settings
# Every Jupyter server started from the environment loads cylplan_lab_server, which sends kernel messages
# at once (no Nagle delay: 40 ms a round trip, most of a drag's delay). The Hub image and postBuild too.
SERVER_CONFIG := $(VENV)/etc/jupyter/jupyter_server_config.d

$(STAMP): pyproject.toml requirements.txt setup.py overrides.json jupyter-config/jupyter_server_config.d/cylplan.json $(COMPILED_SOURCES)
	@[ -x $(PY) ] || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) -m pip install --quiet --no-deps --no-build-isolation -e .
	@# Students are served this environment: nbgrader's instructor panels stay off (its CLI grades, lessons/README.md).
	@for plugin in create-assignment formgrader course-list; do \
	  $(VENV)/bin/jupyter labextension disable --level=sys_prefix @jupyter/nbgrader:$$plugin >/dev/null 2>&1 || true; done
	@mkdir -p $(LAB_SETTINGS) && cp overrides.json $(LAB_SETTINGS)/overrides.json
	@mkdir -p $(SERVER_CONFIG) && cp jupyter-config/jupyter_server_config.d/cylplan.json $(SERVER_CONFIG)/cylplan.json
	@touch $(STAMP)

# OMPL (the bench extra, requirements-bench.txt) for the tests that compare with RRT-Connect, kept out of
# the environment students get: `make test` puts it on PYTHONPATH for those tests only (marker "ompl").
BENCH_EXTRA := .bench-extra
$(BENCH_EXTRA)/.installed: requirements-bench.txt | $(STAMP)
	$(PY) -m pip install --quiet --no-deps --target $(BENCH_EXTRA) -r requirements-bench.txt
	@touch $@

# JupyterHub's proxy for the Hub tests (tests/test_hub_browser.py), from npm into .hub-node/ (gitignored).
CHP_VERSION := 5.3.0
HUB_PROXY := .hub-node/.configurable-http-proxy-$(CHP_VERSION)
$(HUB_PROXY):
	npm install --prefix .hub-node --no-audit --no-fund --silent configurable-http-proxy@$(CHP_VERSION)
	@touch $(HUB_PROXY)
# axe-core, the accessibility engine the browser tests run on every output area (WCAG 2.1 A and AA rules).
AXE_VERSION := 4.10.2
AXE_CORE := .hub-node/.axe-core-$(AXE_VERSION)
$(AXE_CORE): | $(HUB_PROXY)
	npm install --prefix .hub-node --no-audit --no-fund --silent axe-core@$(AXE_VERSION)
	@touch $(AXE_CORE)

## Open JupyterLab on the welcome notebook, on 127.0.0.1 only. It serves classroom/: the notebooks and the
## released lessons, never the instructor's sources with their solutions.
lab: $(STAMP) classroom
	$(VENV)/bin/jupyter lab --ip=127.0.0.1 --port=$(PORT) $(ROOT_FLAG) --ServerApp.root_dir=classroom \
	  --LabApp.default_url=/lab/tree/notebooks/00-welcome.ipynb

# pytest-xdist: files are shared out whole (each notebook runs in one kernel, each file's servers are its own),
# in the order tests/conftest.py gives them (the longest first), not by their number of tests.
TEST_WORKERS ?= 4
PYTEST := CYLPLAN_RUNNING_AS_TEST=1 CYLPLAN_EXPECT_COMPILED=$(HAVE_CC) $(PY) -m pytest -p no:cacheprovider
## Run the whole suite: library, notebooks (nbval), lessons, browser, hardware, Hub and firmware tests, in
## the environment `make lab` builds; then the tests that need OMPL, with the bench extra on PYTHONPATH.
test: $(STAMP) $(HUB_PROXY) $(AXE_CORE) $(BENCH_EXTRA)/.installed
	$(PYTEST) -n $(TEST_WORKERS) --dist loadfile --no-loadscope-reorder --durations=15 --nbval-lax --nbval-current-env -m "not ompl and not guide" \
	  tests notebooks lessons
	PYTHONPATH=$(CURDIR)/$(BENCH_EXTRA) $(PYTEST) -m ompl --durations=5 tests

## The library's unit tests alone: no browser, Hub, simulator, emulator process or 300-scene statistics.
test-fast: $(STAMP)
	$(PY) -m pytest -p no:cacheprovider -n 2 -m "not slow and not integration and not ompl" tests

## The whole suite with two CPU-bound processes beside it: a test that needs an idle machine is broken.
test-loaded:
	@$(PYTHON) -c "while True: pass" & hog1=$$!; $(PYTHON) -c "while True: pass" & hog2=$$!; \
	  trap 'kill $$hog1 $$hog2 2>/dev/null' EXIT INT TERM; $(MAKE) test

## Benchmarks: ratios against baselines measured in the same run; then the planner benchmark of issue #13
## (cylplan.bench, about 12 min on 2 cores) into docs/bench/, the committed report.
bench: $(STAMP) $(BENCH_EXTRA)/.installed
	-$(PY) -m pip install --quiet roboticstoolbox-python
	PYTHONPATH=$(CURDIR)/$(BENCH_EXTRA) $(PY) benchmarks/run.py
	PYTHONPATH=$(CURDIR)/$(BENCH_EXTRA) $(PY) -m cylplan bench --size full --workers 2 --out docs/bench

## Sizing a JupyterHub: memory and CPU per student, replan latency with N students at once (README, docs/deploy.md).
sizing: $(STAMP)
	$(PY) benchmarks/bench_sizing.py $(SIZING_ARGS)

## A screenshot of every notebook run in JupyterLab in headless Chromium, for reviewers (docs/screens/).
screens: $(STAMP)
	CYLPLAN_SAVE_SCREENSHOTS=1 CYLPLAN_RUNNING_AS_TEST=1 $(PY) -m pytest -p no:cacheprovider -q tests/test_pages_browser.py tests/test_viz_browser.py

## What students are served: copies of the notebooks and of the released lessons, never links into the repository
## (a kernel started there finds no path to lessons/source). A copy a student has changed is kept; a copy
## left as it was is refreshed when the repository's version changes; `make classroom-reset` starts afresh.
classroom:
	@for d in notebooks lessons; do if [ -L classroom/$$d ]; then rm classroom/$$d; fi; done
	@$(PY) tools/classroom.py notebooks lessons/release classroom

classroom-reset:
	rm -rf classroom/notebooks classroom/lessons
	@$(PY) tools/classroom.py notebooks lessons/release classroom

## The student versions of the lessons: nbgrader clears the solutions of lessons/source/* into lessons/release/*.
assignments: $(STAMP)
	cd lessons && PATH=$(CURDIR)/$(VENV)/bin:$$PATH nbgrader generate_assignment "*" --force --log-level=WARN
	@# lessons/gradebook.db (ignored by git) now lists the assignments: `nbgrader autograde` needs it.

## The paper's two experiments as HTML viewers and PNG figures.
demo: $(STAMP)
	$(PY) -m cylplan demo --out demo

## Regenerate cylplan/_kinematics.py from the sympy derivation.
generate: $(STAMP)
	$(PY) -m cylplan.symbolic

clean:
	rm -rf $(VENV) $(BENCH_EXTRA) .pytest_cache .hypothesis demo build cylplan/*.so cylplan_compiled__mypyc*.so
