"""A fuzzing campaign over tree and world files, by hand: N mutants, and what became of them.

    .venv/bin/python scripts/fuzz_inputs.py --mutants 2000 --seed 1 [--out findings/]

Mutants are drawn as in the test suite (``tests/inputs/fuzzing.py``): our own trees (``trees/``,
the tests' YAML/XML) and worlds (``sim_worlds/``) with byte flips, truncation, control
characters, deep nesting, NaN/inf/huge numbers, deleted keys, YAML tags, dropped or doubled
lines, other encodings. Every mutant must be refused with one clean line, or accepted and really
good, within 10 s. Prints the counts (mutants, refused, accepted, and the findings by kind:
tracebacks, unclean messages, wrongly accepted inputs, hangs) and writes each finding's bytes to
``--out`` to replay it. Exit 1 when there is a finding.
"""

from __future__ import annotations

import argparse
import random
import sys
import tempfile
import time
from collections import Counter
from functools import partial
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "inputs"))

import fuzzing  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mutants", type=int, default=2000, help="how many (default 2000), trees and worlds alike")
    parser.add_argument("--seed", type=int, default=1, help="the campaign's seed (default 1)")
    parser.add_argument("--out", type=Path, default=None, help="folder for the findings' files (default: none kept)")
    args = parser.parse_args(argv)
    rng = random.Random(args.seed)
    t0 = time.perf_counter()
    trees, worlds = fuzzing.TreeOracle(), fuzzing.WorldOracle()
    print(f"oracles ready in {time.perf_counter() - t0:.1f} s", flush=True)
    work = Path(tempfile.mkdtemp(prefix="capermoma-fuzz-"))
    counts: Counter[str] = Counter()
    slowest = (0.0, "")
    seeds = [(s, "tree") for s in fuzzing.TREE_SEEDS] + [(s, "world") for s in fuzzing.WORLD_SEEDS]
    t_run = time.perf_counter()
    for i in range(args.mutants):
        # half trees, half worlds: pick the kind first, then one of its seed files
        kind = "tree" if i % 2 == 0 else "world"
        seed = rng.choice([s for s, k in seeds if k == kind])
        mutant = fuzzing.mutate(rng, seed)
        path = work / f"mutant{seed.suffix}"
        path.write_bytes(mutant.data)
        counts[f"{kind} mutants"] += 1
        try:
            # bound now: the check runs in this iteration, with this mutant's path
            check = partial(trees.check_file, path, work) if kind == "tree" else partial(worlds.check_file, path)
            verdict, seconds = fuzzing.timed(check)
            counts[f"{kind} {verdict}"] += 1
            if seconds > slowest[0]:
                slowest = (seconds, f"{seed.name} {mutant.edits}")
        except fuzzing.Finding as finding:
            counts[f"finding: {finding.kind}"] += 1
            print(f"#{i} {seed.name} {mutant.edits}: {str(finding)[:400]}", flush=True)
            if args.out is not None:
                args.out.mkdir(parents=True, exist_ok=True)
                (args.out / f"finding{i}-{seed.stem}{seed.suffix}").write_bytes(mutant.data)
        if (i + 1) % 500 == 0:
            print(f"... {i + 1} mutants, {time.perf_counter() - t_run:.0f} s", flush=True)
    worlds.close()
    findings = sum(v for k, v in counts.items() if k.startswith("finding"))
    print(
        f"\n{args.mutants} mutants (seed {args.seed}) in {time.perf_counter() - t_run:.0f} s; "
        f"slowest case {slowest[0]:.2f} s ({slowest[1]})"
    )
    for key in sorted(counts):
        print(f"  {key}: {counts[key]}")
    for kind in ("traceback", "message", "accepted", "hang"):
        print(f"  {kind}s: {counts.get(f'finding: {kind}', 0)}")
    return 1 if findings else 0


if __name__ == "__main__":
    sys.exit(main())
