"""Mutation fuzzing of every file kind the tools read (issue 26, item 7).

    python benchmarks/fuzz_files.py --cases 100000 [--seed 0] [--kinds lawset,world,...] [--out DIR]

Each case mutates one seed file of a kind (the shipped lawsets, worlds, interpretations,
scenarios and sweep specs; a calibrated interpretation; an episode log written by the planner; a
world-model checkpoint's JSON header, saved with the shipped model's tensors) with byte
flips, deleted / duplicated / swapped lines, truncation,
NUL bytes, invalid UTF-8, huge integers and floats, wrong-typed TOML values and long names, then
hands the file to the loader the commands use.  A case ends one of four ways: loaded, a clean
:class:`~ddlc.errors.DdlcError`, any other exception (a **traceback**: a bug), or no answer
within ``--bound`` seconds (a **hang**).  The ``engines`` kind mutates a lawset too and, when it
loads, reasons with both engines (``ddlc.Reasoner``, native and clingo) under a drawn semantics
option, on the lawset's own facts and then on a multi-shot sequence of fact changes on one live
engine each: any difference in the proved tags is a fifth outcome, a **divergence** (a bug).
The table counts them per kind; ``--out`` keeps every traceback, hang and divergence case as a
file to rebuild it from.  The generator is seeded: a case is a
(seed, kind, index) triple.  tests/test_fuzz_files.py runs a few hundred cases in CI.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import sys
import tempfile
import time
import traceback
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]

CALIBRATED = """[interpretation]
name = "calibrated"
description = "footprint along the full path, cushion by split conformal prediction"
body = "footprint"
timing = "full_path"
cushion = 0.031

[calibration]
method = "split-conformal"
coverage = 0.9
delta = 0.031
n_calibration = 600
n_holdout = 600
"""

JUNK = ["0", "-1", "1e308", "-1e308", "nan", "inf", "99999999999999999999999999", '""', "[]", "{}",
        "true", '"x"', "[[1]]", "a" * 300, "\x00", "../../etc/passwd", "/proc/kmsg", "'", "=", "[", "]",
        "(", ")", ">", "=>", "[O]", "[\x0bF]", "~", "#", "\u2028", "\ud7ff", "é" * 50]


class Hang(Exception):
    pass


class Divergence(Exception):
    """The native and clingo engines proved different tags."""


def _alarm(signum: int, frame: Any) -> None:
    raise Hang


def seeds() -> dict[str, list[tuple[str, bytes]]]:
    """Seed files per kind: (suffix, bytes)."""
    def files(folder: str, pattern: str) -> list[tuple[str, bytes]]:
        return [(p.suffix, p.read_bytes()) for p in sorted((ROOT / folder).glob(pattern))]

    out = {
        "lawset": files("lawsets", "*.ddl"),
        "world": files("interpretations", "world-*.toml"),
        "interpretation": [f for f in files("interpretations", "*.toml")] + [(".toml", CALIBRATED.encode())],
        "scenario": files("sim/scenarios", "*.toml"),
        "sweep": files("sim/sweeps", "*.toml"),
        "calibration": [(".toml", CALIBRATED.encode())],
        "episodes": [(p.suffix, p.read_bytes()) for p in sorted((ROOT / "tests/data/v1").glob("*.jsonl"))],
    }
    out["engines"] = out["lawset"]
    out["interpretation"] = [s for s in out["interpretation"] if not s[1].startswith(b"[world]")]
    from ddlc.harness.wm.checkpoint import read_checkpoint, resolve_checkpoint

    header, _ = read_checkpoint(resolve_checkpoint("paper-error"))  # its header is what is mutated
    out["checkpoint"] = [(".pt", json.dumps(header, indent=0).encode())]
    return out


def _checkpoint_writer() -> Callable[[Path, bytes], None]:
    """A checkpoint case: the shipped model's tensors under a mutated header."""
    import torch

    from ddlc.harness.wm.checkpoint import FORMAT, read_checkpoint, resolve_checkpoint

    _, state = read_checkpoint(resolve_checkpoint("paper-error"))

    def write(path: Path, header: bytes) -> None:
        torch.save({"format": FORMAT, "header": header.decode("utf-8", "replace"), "state": state}, path)

    return write


def loaders() -> dict[str, Callable[[Path], Any]]:
    from ddlc.analysis.calibrate import read_calibration
    from ddlc.episodes import read_episodes
    from ddlc.experiments.sweep import load_spec
    from ddlc.harness.scenario import load_scenario
    from ddlc.harness.wm.checkpoint import load_checkpoint
    from ddlc.lang.lawset import analyse, load_lawset
    from ddlc.lower.interpret import load_interpretation
    from ddlc.lower.world_file import load_world

    def lawset(p: Path) -> Any:
        analyse(p)  # never raises: diagnostics
        return load_lawset(p)

    def engines(p: Path) -> Any:
        law = load_lawset(p)
        return compare_engines(law.theory, random.Random(p.read_bytes()))

    return {
        "lawset": lawset,
        "world": load_world,
        "interpretation": load_interpretation,
        "scenario": load_scenario,
        "sweep": lambda p: load_spec(p, check=False),
        "calibration": read_calibration,
        "episodes": lambda p: list(read_episodes([p])),
        "checkpoint": load_checkpoint,
        "engines": engines,
    }


def compare_engines(theory: Any, rng: random.Random, shots: int = 3) -> int:
    """Reason over ``theory`` with both engines under a semantics option drawn by ``rng``: its
    own facts, then ``shots`` fact sets drawn from its atoms, on one live engine each.  Raises
    :class:`Divergence` naming the option, the facts and the keys that differ; returns the
    number of decisions compared."""
    from ddlc.errors import DdlcError
    from ddlc.lang.theory import GLit
    from ddlc.reason import Reasoner

    opts = {"ambiguity": rng.choice(["blocking", "propagation"]), "team_defeat": rng.random() < 0.5,
            "well_founded": rng.random() < 0.5}
    nat, asp = Reasoner(theory, "native", **opts), Reasoner(theory, "clingo", **opts)
    atoms = theory.atoms()
    decisions: list[list[GLit]] = [[]]
    for _ in range(shots):
        pick = rng.sample(atoms, rng.randint(0, min(len(atoms), 6)))
        decisions.append([GLit(a, rng.random() < 0.3) for a in pick])
    for facts in decisions:
        got = []
        for r in (nat, asp):
            try:
                got.append(dict(r.reason(facts).proved))
            except DdlcError as e:
                got.append(e)
        n, a = got
        if isinstance(n, DdlcError) and isinstance(a, DdlcError):
            raise n  # both refuse the facts: a clean error
        if isinstance(n, DdlcError) or isinstance(a, DdlcError):
            raise Divergence(f"{opts}, facts {[str(f) for f in facts]}: (native, clingo) {n!r}, {a!r}")
        if a != n:
            diff = {k: (sorted(n.get(k, ())), sorted(a.get(k, ()))) for k in sorted(set(a) | set(n))
                    if a.get(k) != n.get(k)}
            raise Divergence(f"{opts}, facts {[str(f) for f in facts]}: (native, clingo) {diff}")
    return len(decisions)


def mutate(data: bytes, rng: random.Random) -> bytes:
    """One to three random mutations of ``data``."""
    for _ in range(rng.randint(1, 3)):
        op = rng.randrange(9)
        lines = data.split(b"\n")
        if op == 0 and data:  # flip bytes
            b = bytearray(data)
            for _ in range(rng.randint(1, 4)):
                b[rng.randrange(len(b))] = rng.randrange(256)
            data = bytes(b)
        elif op == 1 and len(lines) > 1:  # delete a line
            del lines[rng.randrange(len(lines))]
            data = b"\n".join(lines)
        elif op == 2 and lines:  # duplicate a line
            i = rng.randrange(len(lines))
            lines.insert(i, lines[i])
            data = b"\n".join(lines)
        elif op == 3 and len(lines) > 1:  # swap two lines
            i, j = rng.randrange(len(lines)), rng.randrange(len(lines))
            lines[i], lines[j] = lines[j], lines[i]
            data = b"\n".join(lines)
        elif op == 4 and data:  # truncate
            data = data[: rng.randrange(len(data))]
        elif op == 5 and lines:  # replace a value after '=' or ':' with junk
            i = rng.randrange(len(lines))
            line = lines[i].decode("utf-8", "replace")
            for sep in ("=", ":"):
                if sep in line:
                    line = line.split(sep, 1)[0] + sep + " " + rng.choice(JUNK)
                    break
            lines[i] = line.encode("utf-8", "surrogatepass")
            data = b"\n".join(lines)
        elif op == 6:  # insert a junk token somewhere
            pos = rng.randrange(len(data) + 1)
            data = data[:pos] + rng.choice(JUNK).encode("utf-8", "surrogatepass") + data[pos:]
        elif op == 7:  # invalid UTF-8 or NUL
            pos = rng.randrange(len(data) + 1)
            data = data[:pos] + rng.choice([b"\xff\xfe", b"\x00", b"\xc3"]) + data[pos:]
        elif op == 8 and data.strip().startswith(b"{"):  # an episode line: a field of another type
            out = []
            for raw in lines:
                try:
                    d = json.loads(raw)
                except ValueError:
                    out.append(raw)
                    continue
                if isinstance(d, dict) and d and rng.random() < 0.5:
                    k = rng.choice(sorted(d))
                    d[k] = rng.choice([None, 0, -1, 1e308, "x", [], {}, [1, 2], True])
                out.append(json.dumps(d).encode())
            data = b"\n".join(out)
    return data


def run(cases: int, seed: int = 0, kinds: list[str] | None = None, bound: float = 5.0,
        out: Path | None = None) -> dict[str, Counter[str]]:
    """Run ``cases`` cases spread evenly over ``kinds``; counts per kind and outcome."""
    from ddlc.errors import DdlcError

    sd, ld = seeds(), loaders()
    kinds = kinds or list(ld)
    writers: dict[str, Callable[[Path, bytes], None]] = {}
    if "checkpoint" in kinds:
        writers["checkpoint"] = _checkpoint_writer()
    counts: dict[str, Counter[str]] = {k: Counter() for k in kinds}
    old = signal.signal(signal.SIGALRM, _alarm)
    tmp = Path(tempfile.mkdtemp(prefix="ddlc-fuzz-"))
    try:
        for i in range(cases):
            kind = kinds[i % len(kinds)]
            rng = random.Random(f"{seed}-{kind}-{i}")
            suffix, base = rng.choice(sd[kind])
            data = mutate(base, rng)
            path = tmp / f"case{suffix}"
            writers.get(kind, Path.write_bytes)(path, data)
            signal.setitimer(signal.ITIMER_REAL, bound)
            try:
                ld[kind](path)
                outcome = "loaded"
            except DdlcError:
                outcome = "clean error"
            except Hang:
                outcome = "hang"
            except Divergence as e:
                outcome = "divergence"
                if out is not None:
                    out.mkdir(parents=True, exist_ok=True)
                    (out / f"{kind}-{seed}-{i}{suffix}").write_bytes(path.read_bytes())
                    (out / f"{kind}-{seed}-{i}.txt").write_text(str(e))
            except RecursionError:
                outcome = "traceback"
            except Exception:  # noqa: BLE001 -- what the fuzzer exists to find
                outcome = "traceback"
                if out is not None:
                    out.mkdir(parents=True, exist_ok=True)
                    (out / f"{kind}-{seed}-{i}{suffix}").write_bytes(path.read_bytes())  # as loaded
                    (out / f"{kind}-{seed}-{i}.txt").write_text(traceback.format_exc())
            finally:
                signal.setitimer(signal.ITIMER_REAL, 0)
            if outcome == "hang" and out is not None:
                out.mkdir(parents=True, exist_ok=True)
                (out / f"{kind}-{seed}-{i}-hang{suffix}").write_bytes(path.read_bytes())
            counts[kind][outcome] += 1
    finally:
        signal.signal(signal.SIGALRM, old)
        for f in tmp.iterdir():
            f.unlink()
        tmp.rmdir()
    return counts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--kinds", default="", help="comma-separated (default: every kind)")
    ap.add_argument("--bound", type=float, default=5.0, help="seconds before a case counts as a hang")
    ap.add_argument("--out", type=Path, default=None, help="keep traceback and hang cases here")
    a = ap.parse_args()
    t0 = time.perf_counter()
    counts = run(a.cases, a.seed, [k for k in a.kinds.split(",") if k] or None, a.bound, a.out)
    cols = ("loaded", "clean error", "traceback", "hang", "divergence")
    print("| kind | cases | " + " | ".join(cols) + " |")
    print("|---|---|" + "---|" * len(cols))
    tot: Counter[str] = Counter()
    for kind, c in counts.items():
        tot.update(c)
        print(f"| {kind} | {sum(c.values())} | " + " | ".join(str(c[x]) for x in cols) + " |")
    print(f"| all | {sum(tot.values())} | " + " | ".join(str(tot[x]) for x in cols) + " |")
    print(f"\n{time.perf_counter() - t0:.0f} s; load average {os.getloadavg()}; seed {a.seed}")
    sys.exit(1 if tot["traceback"] or tot["hang"] or tot["divergence"] else 0)


if __name__ == "__main__":
    main()
