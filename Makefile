# lammps-cohesive: one-line entry points (see README.md)
#   make run    build + install into .venv, run the default shear deck, print its summary
#   make test   build + install into .venv, run the whole test suite
#   make campaign   the reduced campaign of inputs/campaigns/reduced.toml
#               (about 4 hours on 2 cores: 4 replicas per shear point), its table and figures in results/
#   make test-compiled-in   the physics and MPI tests against LAMMPS built
#               from source with Open MPI and the styles compiled in, and the
#               physics tests against a serial build of it (-DBUILD_MPI=off)
#   make test-compiled-in-mpi / test-compiled-in-serial   one of the two

VENV    ?= .venv
PYTHON  ?= python3
OUT     ?= runs/shear
ARGS    ?=
CAMPAIGN ?= inputs/campaigns/reduced.toml
RESULTS ?= results
JOBS    ?= $(shell nproc)
BIN      = $(VENV)/bin
SOURCES  = pyproject.toml CMakeLists.txt $(wildcard src/*.cpp src/*.h analysis/cohesive/*.py)

.PHONY: install run test test-compiled-in test-compiled-in-mpi test-compiled-in-serial campaign clean

$(VENV)/.installed: $(SOURCES)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet ".[test,analysis]"
	touch $@

install: $(VENV)/.installed

run: install
	mkdir -p $(OUT)
	$(BIN)/lmp -in inputs/shear.in -log none -var out $(OUT) $(ARGS)
	$(BIN)/cohesive summary $(OUT)

test: install
	PATH="$(abspath $(BIN)):$$PATH" $(BIN)/python -m pytest -q tests

campaign: install
	$(BIN)/cohesive sweep $(CAMPAIGN) --results $(RESULTS) --jobs $(JOBS)
	$(BIN)/cohesive figures $(CAMPAIGN) --results $(RESULTS)

# cluster route: LAMMPS built from source with the styles compiled in, with
# Open MPI and serial (tools/test_compiled_in.sh; fetches Debian's lammps
# sources as root)
test-compiled-in: install
	bash tools/test_compiled_in.sh

test-compiled-in-mpi: install
	COHESIVE_BUILDS=mpi bash tools/test_compiled_in.sh

test-compiled-in-serial: install
	COHESIVE_BUILDS=serial bash tools/test_compiled_in.sh

clean:
	rm -rf build $(VENV) runs
