# fdof: the two set-up commands are `make run` and `make test`; both install what is missing first.
BUILD ?= build
JOBS ?= 2
FUZZ_SECONDS ?= 600
CMAKE_FLAGS ?=

.PHONY: all deps build run test sanitize fuzz bench clean

all: build

deps:
	@scripts/install-deps.sh

$(BUILD)/CMakeCache.txt:
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS) > $(BUILD).configure.log 2>&1 || (cat $(BUILD).configure.log; exit 1)

build: deps $(BUILD)/CMakeCache.txt
	@cmake --build $(BUILD) -j$(JOBS)

# Opens the viewer on the default scene; with no display, renders it headless with its
# error-against-time report.
run: build
	@scripts/run.sh $(BUILD)

# Every test, then a short run of each fuzz target (about 20 s each, seeded with the shipped scenes).
test: build
	@cd $(BUILD) && ctest --output-on-failure -j$(JOBS) --timeout 900
	@JOBS=$(JOBS) scripts/fuzz.sh $(BUILD)-fuzz 20

# The fuzz targets for longer: FUZZ_SECONDS each (default 600); the corpus grows between runs.
fuzz: deps
	@JOBS=$(JOBS) scripts/fuzz.sh $(BUILD)-fuzz $(FUZZ_SECONDS)

# The suite under AddressSanitizer + UndefinedBehaviorSanitizer, the viewer's threading tests
# under ThreadSanitizer (CI runs this after `make test`).
sanitize: deps
	@JOBS=$(JOBS) scripts/sanitize.sh

bench: build
	@$(BUILD)/fdof_bench
	@scripts/bench_viewer.sh $(BUILD)

clean:
	rm -rf $(BUILD) $(BUILD).configure.log build-asan build-tsan build-fuzz build-*.configure.log
