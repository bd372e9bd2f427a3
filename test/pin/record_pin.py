#!/usr/bin/env python3
"""Record the refactoring pin (pin_cases.py says what it is and when to regenerate it):

    .venv/bin/python test/pin/record_pin.py            # writes test/pin/pin.json
    .venv/bin/python test/pin/record_pin.py --check    # compares with it, prints what moved
"""

from __future__ import annotations

import os

# One BLAS thread: the threaded OpenBLAS (numpy's, and the one CasADi's MUMPS links) sums in an order that
# depends on the process's history, and the sensitive plans follow the last bits - the gridded crosswind
# full mission took 88, 92 or 97 IPOPT iterations by what ran before it, 132 every time with one thread.
# Set before numpy or CasADi load.
os.environ["OPENBLAS_NUM_THREADS"] = os.environ["OMP_NUM_THREADS"] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))

from pin_cases import PIN_FILE, Inputs, cases, load_pin, run_case  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="compare with pin.json instead of writing it")
    ap.add_argument("--only", default="", help="--check the cases whose id contains this text only")
    ap.add_argument("--json", metavar="FILE", help="--check: also write what was planned to FILE")
    args = ap.parse_args(argv)
    inputs = Inputs()
    got, t0 = {}, time.perf_counter()
    if args.only and not args.check:
        ap.error("--only needs --check (pin.json is written whole)")
    for c in cases():
        if args.only not in c["id"]:
            continue
        t = time.perf_counter()
        got[c["id"]] = run_case(inputs, c)
        print(f"{c['id']:70s} {got[c['id']]}  {time.perf_counter() - t:5.1f} s", flush=True)
    print(f"{len(got)} cases in {time.perf_counter() - t0:.0f} s")
    if not args.check:
        PIN_FILE.write_text(json.dumps(got, indent=1, sort_keys=True) + "\n")
        print(f"wrote {PIN_FILE}")
        return 0
    if args.json:
        Path(args.json).write_text(json.dumps(got, indent=1, sort_keys=True) + "\n")
    pin, bad = load_pin(), 0
    for k, v in got.items():
        if pin.get(k) != v:
            bad += 1
            print(f"MOVED {k}: pinned {pin.get(k)} now {v}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
