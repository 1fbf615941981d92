"""The test files that use Ray, run round after round on a loaded machine: a test that
passes alone but fails when the cores are busy (or after what other tests leave behind)
shows up here before it turns CI red.

    python benchmarks/stress_tests.py                      # 5 rounds, 2 busy loops
    python benchmarks/stress_tests.py --rounds 3 --busy 1 tests/mappo/test_distributed.py

Each round is one `pytest` process over the files (one shared Ray cluster, as in CI), while
`--busy` processes spin on the CPU at normal priority; a round that fails keeps its pytest
output in `--out` (default: a temporary folder, printed). Prints one row per round and
exits 1 if any failed. On a 2-core machine a round of the default files took 80 minutes
beside a training run, a busy loop and another test suite.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

# every test file that starts Ray actors, a Ray cluster or a Ray-launched sweep
RAY_TEST_FILES = (
    "tests/football_env/test_rllib_env.py",
    "tests/mappo/test_backends.py",
    "tests/mappo/test_distributed.py",
    "tests/mappo/test_gpu_learner.py",
    "tests/mappo/test_ray_launcher.py",
    "tests/mappo/test_rcss_training.py",
    "tests/mappo/test_reservation.py",
    "tests/mappo/test_stop_and_resume.py",
    "tests/mappo/test_tournament.py",
)


def spin() -> None:
    while True:
        pass


def summary_line(output: str) -> str:
    """pytest's last line ("N passed, M skipped in S s"), without its `=` padding."""
    lines = [line for line in output.strip().splitlines() if line.strip()]
    return lines[-1].strip("= ") if lines else "(no output)"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("files", nargs="*", default=list(RAY_TEST_FILES))
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--busy", type=int, default=2, help="busy loops beside the tests")
    parser.add_argument("--out", type=Path, help="folder for the failed rounds' output")
    args = parser.parse_args(argv)
    if args.rounds < 1 or args.busy < 0:
        raise SystemExit("stress_tests: --rounds must be >= 1 and --busy >= 0")
    out = args.out or Path(tempfile.mkdtemp(prefix="stress_tests_"))
    out.mkdir(parents=True, exist_ok=True)
    loops = [multiprocessing.Process(target=spin, daemon=True) for _ in range(args.busy)]
    for loop in loops:
        loop.start()
    print(f"{len(args.files)} files, {args.rounds} rounds, {args.busy} busy loops, "
          f"{os.cpu_count()} cores; failed rounds' output in {out}", flush=True)  # fmt: skip
    print("| round | result | minutes | load (1, 5, 15 min) |", flush=True)
    print("|---:|---|---:|---|", flush=True)
    failed = 0
    try:
        for round_ in range(1, args.rounds + 1):
            start = time.monotonic()
            done = subprocess.run(
                [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *args.files],
                capture_output=True,
                text=True,
                check=False,
            )
            minutes = (time.monotonic() - start) / 60
            if done.returncode != 0:
                failed += 1
                (out / f"round{round_}.log").write_text(done.stdout + done.stderr)
            load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
            print(f"| {round_} | {summary_line(done.stdout)} | {minutes:.1f} | {load} |",
                  flush=True)  # fmt: skip
    finally:
        for loop in loops:
            loop.terminate()
    print(f"\n{args.rounds - failed} of {args.rounds} rounds passed")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
