# The two commands of the README. Both do every set-up step themselves (idempotent).
.PHONY: setup test demo bench clean

setup:
	@bash tools/setup.sh

test: setup
	@bash tools/in_env.sh python -m pytest

demo: setup
	@bash tools/in_env.sh python tools/demo.py

bench: setup
	@bash tools/in_env.sh python bench/run_all.py

clean:
	rm -rf build install log .venv
