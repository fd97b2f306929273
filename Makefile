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

# Main job: the pipeline as far as it is built. Capture: six spoon-lift demonstrations recorded
# by the simulated rig (raw device logs + ground truth), imported into synchronised
# demonstrations with contacts, and the real DexMV recording imported. Learning: the spoon-lift
# strategy graph (segments, frames, constraints in four region types), relaxed for the
# bimanual Allegro robot (workspace comparison per finger), summarised and drawn (DOT; SVG when
# graphviz is installed). Planning: the reach and the press of the learned graph, planned with
# the right wrist's box constraints relative to the spoon and the contacts (the whole graph is
# over-specialised, docs/strategy_planning.md), checked independently. Execution: the plan timed
# (jerk-limited) and run in Bullet, the graph's constraints validated on the simulated run (the
# spoon does not tip in physics yet: reported, not hidden). Generalisation: training and
# held-out test problems for the spoon (dexpbd generalize runs longer than a demo; see
# docs/generalization.md). World model: describe
# the default robot and the bundled scene, solve a collision-free bimanual pre-grasp with
# multi-frame IK (both palms above the bottle and the spoon), and check the result for
# collisions and clearances. Outputs and reports land in $(WORK)/.
demo: build
	@mkdir -p $(WORK)
	$(DEXPBD) synth --task spoon-lift --demos 6 --seed 1 -o $(WORK)/raw --report $(WORK)/synth_report.json
	$(DEXPBD) import $(WORK)/raw/* -o $(WORK)/demos --report $(WORK)/import_report.json
	$(DEXPBD) import datasets/demos/dexmv_relocate_mustard -o $(WORK)/dexmv \
	  --report $(WORK)/import_dexmv_report.json
	$(DEXPBD) rawlog export $(WORK)/demos/spoon-lift_000.json -o $(WORK)/spoon-lift_000.rawlog
	$(DEXPBD) learn $(WORK)/demos -o $(WORK)/strategy.json --report $(WORK)/learn_report.json
	$(DEXPBD) relax $(WORK)/strategy.json -o $(WORK)/relaxed.json --report $(WORK)/relax_report.json
	$(DEXPBD) show $(WORK)/relaxed.json --dot $(WORK)/relaxed.dot --report $(WORK)/show_report.json
	$(DEXPBD) plan $(WORK)/relaxed.json --scene datasets/scenes/spoon_lift_synth.json \
	  --select '^contact|^(position|orientation)\(right/wrist, spoon/com\)/box' --last-arc 1 \
	  -o $(WORK)/plan.json --report $(WORK)/plan_report.json
	$(DEXPBD) execute $(WORK)/plan.json --graph $(WORK)/relaxed.json \
	  --scene datasets/scenes/spoon_lift_synth.json --max-attempts 1 --record-every 10 \
	  -o $(WORK)/run --report $(WORK)/execute_report.json \
	  || echo "demo: the executed plan failed validation in physics (see $(WORK)/execute_report.json)"
	$(DEXPBD) problems --task spoon-lift --count 4 --seed 1 -o $(WORK)/train.json \
	  --holdout 4 --holdout-output $(WORK)/held.json --report $(WORK)/problems_report.json
	$(DEXPBD) info datasets/robots/bimanual_lwr4_allegro.json --report $(WORK)/robot_info.json
	$(DEXPBD) info datasets/scenes/table_three_objects.json --report $(WORK)/scene_info.json
	$(DEXPBD) ik datasets/scenes/table_three_objects.json \
	  --targets datasets/scenes/pregrasp_targets.json --seed 1 --collision-free \
	  -o $(WORK)/pregrasp_q.json --report $(WORK)/ik_report.json
	$(DEXPBD) check datasets/scenes/table_three_objects.json --config $(WORK)/pregrasp_q.json \
	  --fail-on-collision --report $(WORK)/check_report.json
	@echo "demo: reports written to $(WORK)/"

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
