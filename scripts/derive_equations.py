"""Regenerate sloshsim/_total_eqs.py and sloshsim/_rigid_eqs.py from their sympy derivations.

sloshsim/_derivation.py gives the total system under lateral motion and pitch,
sloshsim/_derivation_rigid.py a slosh mass under any rigid motion.

Usage: python scripts/derive_equations.py [--check]

--check exits with status 1 (and writes nothing) if a committed file differs
from what its derivation produces; tests/test_derivation.py runs the same check.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sloshsim import _derivation, _derivation_rigid  # noqa: E402
from sloshsim._io import atomic_path  # noqa: E402

#: Each generated module and the derivation that writes it.
TARGETS = (
    (ROOT / "sloshsim" / "_total_eqs.py", _derivation.generate_source),
    (ROOT / "sloshsim" / "_rigid_eqs.py", _derivation_rigid.generate_source),
)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with the committed file, write nothing")
    args = ap.parse_args(argv)
    status = 0
    for target, generate in TARGETS:
        t0 = time.perf_counter()
        src = generate()
        took = time.perf_counter() - t0
        if args.check:
            same = target.exists() and target.read_text(encoding="utf-8") == src
            print(f"derivation took {took:.1f} s; {target.name} is {'up to date' if same else 'STALE'}")
            status = status if same else 1
            continue
        with atomic_path(target) as tmp:
            Path(tmp).write_text(src, encoding="utf-8")
        print(f"derivation took {took:.1f} s; wrote {target} ({len(src.splitlines())} lines)")
    return status


if __name__ == "__main__":
    raise SystemExit(main())
