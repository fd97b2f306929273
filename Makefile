# The two commands of the README: `make demo` (the main job on the bundled data) and
# `make test` (the test suite). Also: `make bench`, `make test-asan`, `make format`.
BUILD      ?= build
ASAN_BUILD ?= build-asan
JOBS       ?= $(shell nproc)
DEXPBD      = $(BUILD)/apps/dexpbd
WORK       ?= work/demo

.PHONY: deps configure build demo test bench test-asan format clean

deps:
	@bash scripts/install-deps.sh

$(BUILD)/CMakeCache.txt:
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release

configure: deps $(BUILD)/CMakeCache.txt

build: configure
	cmake --build $(BUILD) -j $(JOBS)

# Main job: the whole pipeline on the bundled data, `dexpbd run --task spoon-lift` (docs/run.md):
# six spoon-lift demonstrations synthesised by the simulated rig (raw device logs) -> imported
# and synchronised -> strategy graph learned -> relaxed for the bimanual KUKA + Allegro robot ->
# training and held-out test problems -> generalised (a short evolutionary search; the whole
# search runs longer, docs/generalization.md) -> planned (CBiRRT) -> executed in Bullet and
# validated -> the HTML report $(WORK)/report.html (docs/report.md). Stages whose inputs did not
# change are kept on a second `make demo`. A run whose stages ran but some failed (exit 1, e.g.
# validation in physics) is reported, not hidden; bad input (exit 2) stops the demo. Then: the
# real DexMV hand+object recording imported, a demonstration exported as an MRPT rawlog, and the
# world model (the default robot and a scene described, a collision-free bimanual pre-grasp
# solved with multi-frame IK and checked). Outputs and reports land in $(WORK)/.
DEMO_RUN_OPTIONS ?= --train 2 --holdout 2 --generalize-iterations 1 --generalize-population 2

demo: build
	@mkdir -p $(WORK)
	@$(DEXPBD) run --task spoon-lift -o $(WORK) --seed 1 $(DEMO_RUN_OPTIONS) \
	  --report $(WORK)/run_report.json; rc=$$?; \
	  if [ $$rc -eq 1 ]; then echo "demo: some stages failed (see the table above and $(WORK)/report.html)"; \
	  elif [ $$rc -ne 0 ]; then exit $$rc; fi
	$(DEXPBD) import datasets/demos/dexmv_relocate_mustard -o $(WORK)/dexmv \
	  --report $(WORK)/import_dexmv_report.json
	$(DEXPBD) rawlog export $(WORK)/demos/spoon-lift_000.json -o $(WORK)/spoon-lift_000.rawlog
	$(DEXPBD) info datasets/robots/bimanual_lwr4_allegro.json --report $(WORK)/robot_info.json
	$(DEXPBD) info datasets/scenes/table_three_objects.json --report $(WORK)/scene_info.json
	$(DEXPBD) ik datasets/scenes/table_three_objects.json \
	  --targets datasets/scenes/pregrasp_targets.json --seed 1 --collision-free \
	  -o $(WORK)/pregrasp_q.json --report $(WORK)/ik_report.json
	$(DEXPBD) check datasets/scenes/table_three_objects.json --config $(WORK)/pregrasp_q.json \
	  --fail-on-collision --report $(WORK)/check_report.json
	@echo "demo: reports written to $(WORK)/; open $(WORK)/report.html"

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

bench: build
	$(BUILD)/bench/kinematics_bench --benchmark_repetitions=1
	$(BUILD)/bench/collision_bench --benchmark_repetitions=1
	$(BUILD)/bench/import_bench --benchmark_repetitions=1
	$(BUILD)/bench/constraints_bench --benchmark_repetitions=1
	$(BUILD)/bench/evaluation_bench --benchmark_repetitions=1
	$(BUILD)/bench/learn_bench --benchmark_repetitions=1
	$(BUILD)/bench/projection_bench --benchmark_repetitions=1
	$(BUILD)/bench/timing_bench --benchmark_repetitions=1
	$(BUILD)/bench/simulation_bench --benchmark_repetitions=1
	$(BUILD)/bench/generalize_bench --benchmark_repetitions=1

test-asan: deps
	cmake -S . -B $(ASAN_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDEXPBD_SANITIZE=ON \
	  -DDEXPBD_BUILD_BENCH=OFF
	cmake --build $(ASAN_BUILD) -j $(JOBS)
	cd $(ASAN_BUILD) && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  ctest --output-on-failure -j $(JOBS)

format:
	find core capture segmentation constraints planning generalize mapping simulation apps tests bench -name '*.cpp' -o -name '*.hpp' | xargs clang-format -i

clean:
	rm -rf $(BUILD) $(ASAN_BUILD)
