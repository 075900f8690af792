# The two commands of the README: `make run` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install run test fuzz soak monkey lint assets bench bench-fullbody docs-gif clean clean-cache

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	@echo "compiling the numba kernels once (cached on disk)..."
	$(BIN)/kinematics fk assets/skeleton.asf assets/walk.amc -o $(VENV)/smoke.npz > /dev/null
	$(BIN)/kinematics ik assets/skeleton.asf assets/rest.amc --chain lhumerus:lhand \
		--target 0 0 0 --max-iterations 1 -o $(VENV)/smoke.amc > /dev/null; test $$? -le 1
	touch $(STAMP)

run: install
	$(BIN)/kinematics-viewer

test: install
	$(BIN)/python -m pytest

# The reader and solver fuzz tests with many more seeded examples (a few minutes).
FUZZ_EXAMPLES ?= 2000
fuzz: install
	KINEMATICS_FUZZ_EXAMPLES=$(FUZZ_EXAMPLES) $(BIN)/python -m pytest -q \
		tests/kinematics/formats/test_fuzz_readers.py tests/kinematics/formats/test_fuzz_bvh.py \
		tests/kinematics/edit/test_fuzz_sidecar.py tests/kinematics/ik/test_fuzz_solver.py

# The viewer's soak test (benchmarks/soak_viewer.py): its own Xvfb, minutes of scripted use;
# fails if memory grows by more than 10% after the warm-up or any step raised.
SOAK_MINUTES ?= 3
soak: install
	$(BIN)/python benchmarks/soak_viewer.py --minutes $(SOAK_MINUTES)

# The viewer's GUI monkey (benchmarks/monkey_viewer.py): its own Xvfb, seeded random clicks, drags,
# keys, typing, resizes and file opens; fails on a traceback, a crash, a frame over 2 s, a hang or
# a NaN in the trace; the reports (figures, findings, every action) go to out/monkey-SEED.json.
# Not part of `make test`.
MONKEY_SEEDS ?= 1 2
MONKEY_MINUTES ?= 5
monkey: install
	mkdir -p out; status=0; for seed in $(MONKEY_SEEDS); do \
		$(BIN)/python benchmarks/monkey_viewer.py --seed $$seed --minutes $(MONKEY_MINUTES) \
			--report out/monkey-$$seed.json || status=1; \
	done; exit $$status

lint: install
	$(BIN)/ruff check . && $(BIN)/ruff format --check .

assets: install
	$(BIN)/python assets/make_assets.py

# The README's animated GIF: the right hand's target dragged up and out while the bundled
# wave plays, the chain following with 20 iterations a frame (the overlays show the error).
docs-gif: install
	$(BIN)/kinematics-viewer --headless --video docs/ik-drag.gif --size 480x270 \
		--chain rclavicle:rhand --target-to -10,24,7 --max-iterations 20 --on-failure keep \
		--overlay frame,error,plot assets/skeleton.asf assets/wave.amc

bench: install
	for script in benchmarks/bench_*.py; do $(BIN)/python $$script || exit 1; done

# Full-body posing on CMU 01 side by side with mink (benchmarks/bench_fullbody.py). The first run
# makes the peer's own environment, out/peer-venv (pip install mink mujoco daqp): mink is never a
# dependency of the project.
bench-fullbody: install
	$(BIN)/python benchmarks/bench_fullbody.py --install-peer

# numba checks only the defining file's timestamp: after editing a kernel that
# others inline (core/fk_kernel.py, ik/jacobian.py, ik/compiled/linalg.py, ik/compiled/rules.py, ik/compiled/ccd.py), drop the compiled cache.
clean-cache:
	find kinematics -name '*.nbi' -delete -o -name '*.nbc' -delete

clean: clean-cache
	rm -rf $(VENV) build *.egg-info
