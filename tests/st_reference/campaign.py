"""The long differential campaign: ``python -m tests.st_reference.campaign N``.

Generates N random programs (in batches compiled as one file), compares each with the
reference and prints the count and every disagreement; exit status 1 when any.
``--seed`` picks the campaign (the same seed, the same programs); ``--out FILE`` also
writes the findings there.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from tests.st_reference.differential import Tally, compare_batch
from tests.st_reference.generator import program_from_seed


def campaign(count: int, batch: int, seed_value: int, report_every: float = 60.0) -> Tally:
    """Compare the programs of seeds ``seed * 10**9 + 0 .. count - 1``, ``batch`` to a
    file; print progress and each disagreement as it is found."""
    tally = Tally()
    started = last = time.monotonic()
    base = seed_value * 10**9
    for first in range(0, count, batch):
        known = len(tally.findings)
        seeds = range(base + first, base + min(first + batch, count))
        compare_batch([program_from_seed(s) for s in seeds], tally)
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
    tally = campaign(args.count, args.batch, args.seed)
    elapsed = time.monotonic() - started
    print(f"campaign seed {args.seed}: {tally.compared} programs compared, "
          f"{tally.skipped} skipped (too long for the reference), "
          f"{len(tally.findings)} disagreements, {elapsed:.0f} s")
    text = "\n\n".join(tally.findings)
    if text:
        print(text)
    if args.out is not None:
        args.out.write_text(text + "\n")
    return 1 if tally.findings else 0


if __name__ == "__main__":
    sys.exit(main())
