#!/usr/bin/env python3
"""Record the refactoring pin (pin_cases.py says what it is and when to regenerate it):

    .venv/bin/python test/pin/record_pin.py            # writes test/pin/pin.json
    .venv/bin/python test/pin/record_pin.py --check    # compares with it, prints what moved
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from pin_cases import PIN_FILE, Inputs, cases, load_pin, run_case  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="compare with pin.json instead of writing it")
    args = ap.parse_args(argv)
    inputs = Inputs()
    got, t0 = {}, time.perf_counter()
    for c in cases():
        t = time.perf_counter()
        got[c["id"]] = run_case(inputs, c)
        print(f"{c['id']:70s} {got[c['id']]}  {time.perf_counter() - t:5.1f} s", flush=True)
    print(f"{len(got)} cases in {time.perf_counter() - t0:.0f} s")
    if not args.check:
        PIN_FILE.write_text(json.dumps(got, indent=1, sort_keys=True) + "\n")
        print(f"wrote {PIN_FILE}")
        return 0
    pin, bad = load_pin(), 0
    for k, v in got.items():
        if pin.get(k) != v:
            bad += 1
            print(f"MOVED {k}: pinned {pin.get(k)} now {v}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
