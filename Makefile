# pdflow: `make run` sets up (if needed) and runs the default scene on 2 ranks;
# `make test` sets up (if needed) and runs the test suite (serial and MPI tests), the serial
# tests in a pytest process a core (scripts/run_tests.py); `make test-fast` the same without
# the tests marked slow.
VENV ?= .venv
PY := $(VENV)/bin/python
NP ?= 2
SCENE ?=
# Open MPI refuses to run as root without these (CI and these machines run as root).
export OMPI_ALLOW_RUN_AS_ROOT := 1
export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM := 1

.PHONY: setup run test test-fast doctor clean
setup:
	@bash scripts/setup_env.sh

run: setup
	. $(VENV)/bin/activate && mpirun -n $(NP) python -m pdflow run $(SCENE)

test: setup
	$(PY) scripts/run_tests.py tests

# the suite without the tests marked slow (long runs, most MPI runs): for a development loop
test-fast: setup
	$(PY) scripts/run_tests.py -m "not slow" tests

doctor: setup
	. $(VENV)/bin/activate && mpirun -n $(NP) python -m pdflow doctor

clean:
	rm -rf pdflow-out .pytest_cache
