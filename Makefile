# walkerd — two commands: `make demo` and `make test` (see README).
# Everything else is a convenience target over CMake/CTest.

BUILD     ?= build
# The libFuzzer tree (clang; tools/fuzz.sh configures it): `make fuzz`, and the short runs of
# `make test`.
FUZZ_BUILD ?= build-fuzz
JOBS      ?= $(shell nproc)
CMAKE_ARGS ?=
CONFIG    ?= config/walkerd.toml
# Debian's interpreter: it sees python3-matplotlib (a pyenv python3 first on PATH does not).
PYTHON    ?= /usr/bin/python3
DEMO_DIR  ?= $(BUILD)/demo
# Seed 2 draws a fatigue event (legs give out for good); seed 1 a stumble the patient recovers.
SEED      ?= 2

.PHONY: all deps configure build test unit lint format demo fall-eval asan tsan clean train bench \
        soak-hal soak fuzz fuzz-short

all: build

deps:
	@tools/install-deps.sh

$(BUILD)/CMakeCache.txt:
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_EXPORT_COMPILE_COMMANDS=ON $(CMAKE_ARGS)

configure: deps $(BUILD)/CMakeCache.txt

build: configure
	cmake --build $(BUILD) -j $(JOBS)

# The whole suite: set-up, build, lint, every test through ctest, then a short run of each
# fuzzer (a few thousand inputs each from the committed seeds; a crash fails the suite).
test: build
	@tools/lint.sh $(BUILD)
	ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS) --timeout 600
	@grep -h '^SKIPPED: ' $(BUILD)/Testing/Temporary/LastTest.log 2>/dev/null | sort -u || true
	@tools/fuzz.sh --short --build $(FUZZ_BUILD) --jobs $(JOBS)

unit: build
	ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS)

# The full lint: clang-tidy on every product source. `make test` (tools/lint.sh without --all)
# looks again only at the sources changed since their clean verdict in tools/clang-tidy.cache;
# both keep the new clean verdicts there (commit it with the change).
lint: build
	@tools/lint.sh --all $(BUILD)

format:
	@tools/lint.sh --fix $(BUILD)

# The daemon itself on the simulated walker (walkerd --sim): 60 simulated seconds on the elliptic
# path, a patient whose legs give out (seed 2: fatigue at 38.74 s), armed and in TRACK by itself,
# as fast as the CPU allows (DEMO_FLAGS= --fast; empty it to run in real time and watch it with
# `walkerctl --socket $(DEMO_DIR)/walkerd.sock monitor`). It prints the session: the
# prescription followed, the predicted fall, the switch to FALL_GUARD, the patient kept inside
# the support region, the gentle stop together — with times — and the loop's timing. Then the
# same run (same seed, same patient) under the paper's tracking-only baseline, beside it, as
# paper 000 Fig. 11-12 and the relative displacement (tools/plot_fall.py).
DEMO_FLAGS ?= --fast
DEMO_SIM   = --set sim.incoordination.enabled=true --set sim.randomize_cog=true \
             --set sim.randomize_patient=true --set sim.seed=$(SEED)
demo: build
	@mkdir -p $(DEMO_DIR)
	$(BUILD)/bin/walkerd --config $(CONFIG) --sim $(DEMO_FLAGS) --duration 60 \
	  --control-socket $(DEMO_DIR)/walkerd.sock --telemetry $(DEMO_DIR)/run.mcap $(DEMO_SIM) \
	  --set supervisor.auto_arm=true --set 'supervisor.start_mode="track"' \
	  --set 'daemon.metrics.textfile_dir="$(abspath $(DEMO_DIR))"'
	$(BUILD)/bin/walkerctl telemetry $(DEMO_DIR)/run.mcap -o $(DEMO_DIR)/run.csv
	$(BUILD)/bin/walkerctl report $(DEMO_DIR)/run.mcap -o $(DEMO_DIR)/report.html
	$(PYTHON) tools/plot_run.py $(DEMO_DIR)/run.csv -o $(DEMO_DIR)/run.png
	$(BUILD)/bin/walkerctl scenario incoordination --config $(CONFIG) --runs 1 --seed $(SEED) \
	  --baseline tracking --plot $(DEMO_DIR)/fall
	@echo "demo: the recording $(DEMO_DIR)/run.mcap (Foxglove, PlotJuggler; docs/telemetry.md), its CSV run.csv"
	@echo "      (+ run.truth.csv, the simulator's truth), the session report $(DEMO_DIR)/report.html, plot $(DEMO_DIR)/run.png;"
	@echo "      paper 000 Fig. 11-12 and the displacement against tracking-only: $(DEMO_DIR)/fall/*.png;"
	@echo "      the Prometheus metrics walkerd wrote last: $(DEMO_DIR)/walkerd.prom (docs/metrics.md)"

# Issue 12's figures (docs/fall_prevention_results.md): the triggers alone and combined, what
# FALL_GUARD follows, and the acceptance runs (200 incoordination and 200 normal runs on fresh
# seeds, every recorded SisFall trial of the validation and test subjects). ~40 min here.
fall-eval: build
	$(PYTHON) tools/fall_prevention.py --walkerctl $(BUILD)/bin/walkerctl --data $(SISFALL)

# Address + undefined-behaviour sanitizers over the whole suite.
asan: deps
	cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DWALKER_SANITIZE=ON
	cmake --build build-asan -j $(JOBS)
	ctest --test-dir build-asan --output-on-failure -j $(JOBS) --timeout 1200

# ThreadSanitizer over every test that runs more than one thread (label `threaded`,
# tests/CMakeLists.txt) and walkerd / walkerctl runs with their threads: only those targets are
# built, at -O1 -g (docs/daemon.md, "ThreadSanitizer"). The first report ends the test.
TSAN_OPTIONS ?= halt_on_error=1 second_deadlock_stack=1 suppressions=$(abspath tests/tsan.supp)
tsan: deps
	cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DWALKER_TSAN=ON \
	  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g -DNDEBUG"
	cmake --build build-tsan -j $(JOBS) --target threaded_tests
	TSAN_OPTIONS="$(TSAN_OPTIONS)" ctest --test-dir build-tsan -L threaded --output-on-failure \
	  -j $(JOBS) --timeout 1200
	@grep -h -E '^(contention|forced overlap|threads|walkersim \(threads\)): ' \
	  build-tsan/Testing/Temporary/LastTest.log | sort || true

bench: build
	$(BUILD)/bin/walker-bench

# Retrains the fall model from the raw SisFall archives (Debian's PyTorch, CPU, single thread,
# seeds fixed; under an hour on the project machine): writes config/fall_model.bin and
# tests/data/fall/, prints progress and the validation (and held-out test) metrics, and draws
# the alarm's trade-off curve and reliability diagram (build/fall-train/fall_*.png; the
# committed ones are docs/img/fall_*.png).
SISFALL ?= ../shared/data/sisfall
train:
	@tools/install-deps.sh --with-training
	nice -n 10 $(PYTHON) tools/train_fall.py --data $(SISFALL)
	$(PYTHON) tools/plot_fall_tradeoff.py build/fall-train/report.json -o build/fall-train/fall \
	  --markdown build/fall-train/tradeoff.md

# Issue 23: the walkers' own recordings in the fall model's training (docs/fall_predictor.md,
# "Retraining on the walkers' own recordings"). sim-recordings: SIM_TRIALS MCAP recordings made
# by `walkerd --sim` playing SisFall trials (training and validation subjects, falls and
# activities) as the chest IMU, with `walkerctl mark` marks, in $(RECORDINGS) (~30 s here).
# train-recordings: a short retraining on RECORDINGS (any folder of *.mcap) together with SisFall
# — one member, 6 epochs, ~4 min — printing the validation figures per source (SisFall, recordings);
# its model, vectors and report go to build/fall-train-recordings/, never config/fall_model.bin.
# Neither is part of `make test`.
RECORDINGS ?= $(BUILD)/sim-recordings
SIM_TRIALS ?= 20
RECORDINGS_EPOCHS ?= 6
.PHONY: sim-recordings train-recordings
sim-recordings: build
	@tools/install-deps.sh --with-training
	$(PYTHON) tools/make_sim_recordings.py $(RECORDINGS) --trials $(SIM_TRIALS) \
	  --walkerd $(BUILD)/bin/walkerd --walkerctl $(BUILD)/bin/walkerctl --config $(CONFIG) \
	  --data $(SISFALL)
train-recordings:
	@tools/install-deps.sh --with-training
	nice -n 10 $(PYTHON) tools/train_fall.py --data $(SISFALL) --recordings $(RECORDINGS) \
	  --epochs $(RECORDINGS_EPOCHS) --members 1 --jobs 1 --validate-from 2 --validate-every 2 \
	  --no-test --report build/fall-train-recordings/report.json \
	  --model-out build/fall-train-recordings/fall_model.bin \
	  --vectors-out build/fall-train-recordings/vectors

# The fuzzers' long runs (docs/fuzzing.md): 1,000,000 executions each (FUZZ_RUNS), corpus kept
# in $(FUZZ_BUILD)/corpus/, execs and coverage per fuzzer in $(FUZZ_BUILD)/fuzz-summary.txt.
FUZZ_RUNS ?= 1000000
fuzz: deps
	tools/fuzz.sh --runs $(FUZZ_RUNS) --build $(FUZZ_BUILD) --jobs $(JOBS)

fuzz-short: deps
	tools/fuzz.sh --short --build $(FUZZ_BUILD) --jobs $(JOBS)

clean:
	rm -rf $(BUILD) build-asan build-tsan $(FUZZ_BUILD)

# walkerd + walkersim as two processes for 60 s on the elliptic path: tracked, 0 IMU samples lost,
# 0 overruns (issue 11; run it on a quiet machine: it judges real-time behaviour).
.PHONY: hil
hil: build
	/usr/bin/python3 tests/cli/walkerd_checks.py hil $(BUILD)/bin $(CONFIG) $(BUILD)/hil 60

# The live loop's wake-up lateness beside cyclictest's, 100/400/1000 Hz, idle and one core
# loaded, 60 s each (about 13 min; docs/results.md). Run on a quiet machine.
.PHONY: latency
latency: build
	@tools/install-deps.sh --with-latency
	$(PYTHON) tools/latency_compare.py --bin $(BUILD)/bin --config $(CONFIG) --json $(BUILD)/latency.json

# The fault-injection matrix, walkerd against walkersim (issue 13): every row, then the table
# with the measured reaction times in docs/fault_matrix.md (about 4 min here), then the UDP
# authentication figures (10 000 spoofed / unauthenticated / replayed datagrams, a 50 000/s
# flood; about 1.5 min) appended to it.
.PHONY: fault-matrix
fault-matrix: build
	$(PYTHON) tools/fault_matrix.py --bin $(BUILD)/bin --config $(CONFIG) --doc docs/fault_matrix.md \
	  --auth-json $(BUILD)/udp_auth.json

# Issue 22 (docs/results.md): 60 s in TRACK per phase against walkersim with the sensors named,
# unflooded, then 50 000 and 200 000 datagrams/s from another address and from the camera's own
# with bad HMACs (~6 min); and the loop's lateness at 100 and 400 Hz, idle and with every core
# busy (stress-ng), with and without SCHED_FIFO and pinning (~6 min). Each writes its JSON here.
.PHONY: flood-figures load-figures
flood-figures: build
	$(PYTHON) tools/udp_flood_figures.py --bin $(BUILD)/bin --config $(CONFIG) \
	  --json $(BUILD)/udp_flood.json
load-figures: build
	$(PYTHON) tools/load_figures.py --bin $(BUILD)/bin --config $(CONFIG) --json $(BUILD)/load.json

# walkersim + walkerctl hal-check for 60 s each: clean, and with 1 % IMU garbage (docs/results.md).
soak-hal: build
	tests/cli/walkersim_hal_check.sh $(BUILD)/bin $(CONFIG) 60 "c['imu']['lost'] == 0"
	tests/cli/walkersim_hal_check.sh $(BUILD)/bin $(CONFIG) 60 "c['imu']['lost'] == 0" \
	  --set walkersim.faults.imu_garbage_probability=0.01

# walkerd's own loop (LoopRunner, Channels, SimSession) for 24 simulated hours at 100 Hz, an
# operator script arming, training, stopping and resetting it, and one of 12 faults injected at
# the simulated HAL every few simulated minutes (docs/soak.md). Fails, naming the check, on an
# undetected fault, a SAFE_STOP without one, a counter off by one, a force outside the limits or
# RSS growth; compute time is reported (this shared machine's speed is not judged). About 30 min
# here. SOAK_HOURS=1 for a shorter one; the report: $(BUILD)/soak/soak.{txt,json}.
SOAK_HOURS ?= 24
soak: configure
	cmake --build $(BUILD) -j $(JOBS) --target walker-soak
	@mkdir -p $(BUILD)/soak
	@$(BUILD)/bin/walker-soak --config $(CONFIG) --hours $(SOAK_HOURS) \
	  --json $(BUILD)/soak/soak.json > $(BUILD)/soak/soak.txt; rc=$$?; cat $(BUILD)/soak/soak.txt; exit $$rc

# The Debian package, build/walkerd_VERSION-1_ARCH.deb: the three programs, the systemd unit, the
# default configuration and model (docs/daemon.md, "systemd and packaging").
.PHONY: package
package: configure
	cmake --build $(BUILD) -j $(JOBS) --target walkerd walkerctl walkersim
	cd $(BUILD) && cpack -G DEB

# The package booted under a real systemd (tests/pkg/system_test.py; docs/daemon.md, "The system
# test"): a cached Debian 12 root (debootstrap, once) in systemd-nspawn, apt-get install of the
# .deb, walkersim inside, every check of the unit named. `make test` runs it too (ctest), or says
# SKIPPED and why. About 2 min cached; the first run builds the root (a few minutes more).
.PHONY: system-test
system-test: configure
	@tools/install-deps.sh
	cmake --build $(BUILD) -j $(JOBS) --target walkerd walkerctl walkersim
	ctest --test-dir $(BUILD) -R '^pkg.system_test' --timeout 1500 -V

# Regenerates config/walkerd.toml from the configuration table (src/app/config_keys_*.cpp);
# test_config_table fails while the committed file differs from it.
.PHONY: config-defaults
config-defaults: configure
	cmake --build $(BUILD) --target walkerctl
	$(BUILD)/bin/walkerctl config defaults > config/walkerd.toml
