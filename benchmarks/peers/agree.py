"""Do ddlc's native engine and SPINdle reach the same conclusions on the benchmark families?

    python benchmarks/peers/agree.py --spindle /tmp/spindle/build [--rules 200]

For every benchmark row SPINdle has an option for, the family is built at about ``--rules``
rules, written as DFL, reasoned by SPINdle (conclusions written out) and by ``NativeEngine``
on the same theory.  Prints per row the number of ``+d`` conclusions of each, and every
literal whose tags differ.  Compared are the plain literals both report; SPINdle reports
only literals the theory mentions (ddlc also the complement of every atom, and the
``[O]``/``[P]`` keys, left out here), so literals only one side reports are counted apart.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE.parent.parent), str(HERE.parent)]

from peers import dfl, spindle  # noqa: E402


@dataclass
class Agreement:
    """How one row's conclusions compare."""

    row: str
    rules: int
    plus_d: tuple[int, int]  # (ddlc, SPINdle)
    differ: dict[str, tuple[set[str], set[str]]] = field(default_factory=dict)
    compared: int = 0  # literals both report
    only_ddlc: int = 0  # plain literals (not [O]/[P]) only ddlc reports
    only_spindle: int = 0

    @property
    def ok(self) -> bool:
        return not self.differ and self.plus_d[0] == self.plus_d[1]


def compare(row: str, family: str, sem: dict, rules: int, build: str | Path,
            timeout: float = 120.0) -> Agreement | str:
    """One row: native and SPINdle on the same theory of about ``rules`` rules."""
    from ddlc.reason import families
    from ddlc.reason.conclusions import Semantics
    from ddlc.reason.native import NativeEngine

    theory = families.build(family, *families.for_size(family, rules))
    ours = NativeEngine(theory, Semantics(**sem)).reason([])
    mine = {k: set(v) for k, v in ours.proved.items()}
    with tempfile.TemporaryDirectory(prefix="agree_") as tmp:
        path = Path(tmp) / "t.dfl"
        path.write_text(dfl.theory(theory), encoding="utf-8")
        out = Path(tmp) / "t.out"
        r = spindle.run(build, path, sem, timeout, conclusions=out)
        if isinstance(r, str):
            return r
        theirs = spindle.read_conclusions(out)
    mine = {k: v for k, v in mine.items() if v and not k.startswith("[")}  # SPINdle: no modes here
    a = Agreement(row, len(theory.rules),
                  (sum("+d" in t for t in mine.values()), sum("+d" in t for t in theirs.values())))
    both = mine.keys() & theirs.keys()
    a.compared = len(both)
    for k in both:
        if mine[k] != theirs[k]:
            a.differ[k] = (mine[k], theirs[k])
    a.only_ddlc = len(mine.keys() - theirs.keys())
    a.only_spindle = len(theirs.keys() - mine.keys())
    return a


def main() -> None:
    from _common import ROWS

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--spindle", required=True, help="build folder of build_spindle.sh")
    ap.add_argument("--rules", type=int, default=200)
    args = ap.parse_args()
    bad = 0
    print(f"| {'row':22} | {'rules':>5} | +d ddlc | +d SPINdle | compared | differ "
          f"| only ddlc | only SPINdle |")
    print("|" + "|".join("-" * w for w in (24, 7, 9, 12, 10, 8, 11, 14)) + "|")
    for name, fam, sem in ROWS:
        if dfl.options(sem) is None:
            print(f"| {name:22} | {'-':>5} | {'not comparable: SPINdle has no such option':^74} |")
            continue
        a = compare(name, fam, sem, args.rules, args.spindle)
        if isinstance(a, str):
            bad += 1
            print(f"| {name:22} | {a} |")
            continue
        bad += not a.ok
        print(f"| {name:22} | {a.rules:>5} | {a.plus_d[0]:>7} | {a.plus_d[1]:>10} | "
              f"{a.compared:>8} | {len(a.differ):>6} | {a.only_ddlc:>9} | {a.only_spindle:>12} |")
        for k, (m, t) in sorted(a.differ.items())[:5]:
            print(f"    {k}: ddlc {sorted(m)}  SPINdle {sorted(t)}")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
