"""The long differential campaign: ``python -m tests.st_reference.campaign N``.

Generates N random programs (in batches compiled as one file), compares each with the
reference and prints the count and every disagreement; exit status 1 when any.
``--seed`` picks the campaign (the same seed, the same programs); ``--out FILE`` also
writes the findings there.
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from collections import Counter
from pathlib import Path

from tests.st_reference.differential import Tally, compare_batch
from tests.st_reference.generator import program_from_seed
from tests.st_reference.program import Program, program_text

#: What a campaign counts the programs of (a program may have several).
FEATURES = {
    "TIME/LTIME": re.compile(r"\b(?:L?TIME|LT|T)#|:L?TIME;"),
    "TOD/DATE/DT": re.compile(r"\b(?:TOD|D|DT|DATE|DATE_AND_TIME|TIME_OF_DAY)#"),
    "enumerations": re.compile(r"^TYPE E\d", re.M),
    "structs": re.compile(r"STRUCT "),
    "multi-dimensional arrays": re.compile(r"ARRAY\[[^\]]*,"),
    "globals": re.compile(r"^VAR_GLOBAL", re.M),
}


def features(program: Program, counts: Counter[str]) -> None:
    """Count the features of ``program`` into ``counts``."""
    text = program_text(program)
    counts.update(name for name, pattern in FEATURES.items() if pattern.search(text))


def campaign(count: int, batch: int, seed_value: int, report_every: float = 60.0,
             counts: Counter[str] | None = None) -> Tally:
    """Compare the programs of seeds ``seed * 10**9 + 0 .. count - 1``, ``batch`` to a
    file; print progress and each disagreement as it is found; count the programs of
    each feature into ``counts``."""
    tally = Tally()
    started = last = time.monotonic()
    base = seed_value * 10**9
    for first in range(0, count, batch):
        known = len(tally.findings)
        seeds = range(base + first, base + min(first + batch, count))
        programs = [program_from_seed(s) for s in seeds]
        for p in programs:
            features(p, counts if counts is not None else Counter())
        compare_batch(programs, tally)
        for finding in tally.findings[known:]:
            print(f"DISAGREEMENT (seeds {seeds.start}..{seeds.stop - 1})\n{finding}",
                  flush=True)
        now = time.monotonic()
        if now - last >= report_every:
            last = now
            print(f"{tally.compared} compared, {tally.skipped} skipped, "
                  f"{len(tally.findings)} disagreements, {now - started:.0f} s", flush=True)
    return tally


def main(argv: list[str] | None = None) -> int:
    """Run a campaign; print its figures and findings."""
    parser = argparse.ArgumentParser(prog="python -m tests.st_reference.campaign")
    parser.add_argument("count", type=int, help="programs to compare")
    parser.add_argument("--batch", type=int, default=20, help="programs per ST file")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, help="also write the findings here")
    args = parser.parse_args(argv)
    started = time.monotonic()
    counts: Counter[str] = Counter()
    tally = campaign(args.count, args.batch, args.seed, counts=counts)
    elapsed = time.monotonic() - started
    print(f"campaign seed {args.seed}: {tally.compared} programs compared, "
          f"{tally.skipped} skipped (too long for the reference), {tally.undefined} not "
          f"compared (a TIME where TwinCAT and the README part), "
          f"{len(tally.findings)} disagreements, {elapsed:.0f} s "
          f"({(tally.compared + tally.skipped + tally.undefined) / elapsed:.2f} programs/s)")
    print("programs with: " + ", ".join(f"{k} {counts[k]}" for k in FEATURES))
    text = "\n\n".join(tally.findings)
    if text:
        print(text)
    if args.out is not None:
        args.out.write_text(text + "\n")
    return 1 if tally.findings else 0


if __name__ == "__main__":
    sys.exit(main())
