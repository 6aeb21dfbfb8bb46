# The interface people and scripts rely on: make demo, make test, make eval, make bench.
SHELL := /bin/bash
export PATH := /usr/bin:$(PATH)

.PHONY: all deps build test demo eval bench model sanitize fuzz clean
all: build

deps:
	@scripts/install_deps.sh

build: deps
	@scripts/build.sh

test: build
	@scripts/run_tests.sh

demo: build
	@scripts/demo.sh

# make eval WORLDS="two_level_ramp /path/to/world.yaml" runs only those.
eval: build
	@scripts/eval.sh $(WORLDS)

bench: build
	@scripts/bench.sh

# Regenerates the ramp detector's data, retrains it and scores it (models/ramp_detector.md).
model: build
	@scripts/make_model.sh

# The unit tests under AddressSanitizer and UndefinedBehaviorSanitizer, in build_sanitize/.
sanitize: deps
	@scripts/sanitize.sh

# Fuzzes the file parsers with libFuzzer, FUZZ_SECONDS (60) each: make fuzz FUZZ_SECONDS=30.
fuzz: deps
	@scripts/fuzz.sh

clean:
	rm -rf build build_sanitize
