# The two commands of the README. Both do every set-up step themselves (idempotent).
.PHONY: setup test demo bench clean

setup:
	@bash tools/setup.sh

test: setup
	@bash tools/in_env.sh python -m pytest

demo: setup
	@bash tools/in_env.sh python tools/demo.py

# Benchmarks print measured figures (ratios against a baseline in the same process); not tests.
bench: setup
	@bash tools/in_env.sh python bench/bench_quality.py
	@bash tools/in_env.sh python bench/bench_engine.py
	@bash tools/in_env.sh python bench/bench_geometry.py
	@bash tools/in_env.sh python bench/bench_ros.py
	@bash tools/in_env.sh python bench/bench_demo.py
	@bash tools/in_env.sh python bench/bench_search.py
	@bash tools/in_env.sh python bench/bench_fuzz.py
	@bash tools/in_env.sh python bench/bench_measures.py

clean:
	rm -rf build install log .venv
