# Laundry Station: `make demo` sets up and runs the main job; `make test` runs the suite.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# Debian packages the project needs at run time: Open3D's libusb, and Chromium for the
# replay browser check.
SYSTEM_PACKAGES := libusb-1.0-0 chromium

.PHONY: demo test lint bench system-deps .venv clean

demo: $(STAMP)
	$(BIN)/laundry run washer-loading --garments 4 --out out/washer-loading

# Two workers, one per core; a test file stays on one worker (its module fixtures are built
# once). `pytest -n 0` runs the suite serially.
test: $(STAMP)
	$(BIN)/python -m pytest -q -n 2 --dist loadfile --durations=10

lint: $(STAMP)
	$(BIN)/ruff check systems stations diagrams benchmarks tests models

bench: $(STAMP)
	@set -e; for script in benchmarks/*.py; do echo "== $$script"; $(BIN)/python $$script; done

.venv: $(STAMP)

$(STAMP): pyproject.toml | system-deps
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $@

# Installs missing Debian packages when run as root; otherwise stops with the exact command.
system-deps:
	@missing=""; for p in $(SYSTEM_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "installing system packages:$$missing"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing >/dev/null; \
	  else \
	    echo "missing system packages:$$missing"; \
	    echo "run: sudo apt-get update && sudo apt-get install -y$$missing"; exit 1; \
	  fi; \
	fi

clean:
	rm -rf $(VENV) out
