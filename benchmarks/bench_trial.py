"""Benchmark: the physics floor against one full trial, and trials/s with workers.

    python benchmarks/bench_trial.py [--repeats 5] [--workers 2]

Same as ``reflexlib bench``; see reflexlib/physics/bench.py for what is measured.
"""
import sys

from reflexlib.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
