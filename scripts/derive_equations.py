"""Regenerate sloshsim/_total_eqs.py from the sympy derivation (sloshsim/_derivation.py).

Usage: python scripts/derive_equations.py [--check]

--check exits with status 1 (and writes nothing) if the committed file differs
from what the derivation produces; tests/test_derivation.py runs the same check.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sloshsim import _derivation  # noqa: E402
from sloshsim._io import atomic_path  # noqa: E402

TARGET = ROOT / "sloshsim" / "_total_eqs.py"


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with the committed file, write nothing")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    src = _derivation.generate_source()
    took = time.perf_counter() - t0
    if args.check:
        same = TARGET.read_text(encoding="utf-8") == src
        print(f"derivation took {took:.1f} s; {TARGET.name} is {'up to date' if same else 'STALE'}")
        return 0 if same else 1
    with atomic_path(TARGET) as tmp:
        Path(tmp).write_text(src, encoding="utf-8")
    print(f"derivation took {took:.1f} s; wrote {TARGET} ({len(src.splitlines())} lines)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
