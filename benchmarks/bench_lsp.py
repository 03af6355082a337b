"""The language server's latency, measured through the protocol: a real LSP client (pytest-lsp's)
starts ``python -m ddlc lsp`` and times, from sending a message to the answer arriving,

- diagnostics after a change: ``didChange`` (one line edited, incremental) until the
  ``publishDiagnostics`` of that file arrives; for the paper lawset and for generated 10^4-rule
  files (``ddlc.reason.families`` printed as lawset text: chain, levels with its superiorities, dag);
- hover and go-to-definition on a rule label, a superiority's label and a body predicate at 10^4 rules.

Each edit waits for its diagnostics and then ``--pause`` seconds, longer than the server's debounce,
so each figure is one analysis (and its publication), not a wait behind the debounce.  The
table gives the median, the 90th percentile and the maximum in milliseconds (wall clock at the
client), for changes the server's mean CPU time per change (from /proc, 10 ms ticks: on a loaded
machine wall time is mostly waiting for a core), and the load average before and after.

    python benchmarks/bench_lsp.py                 # the paper lawset and the three 10^4 files
    python benchmarks/bench_lsp.py --repeat 20 --rules 10000
"""

from __future__ import annotations

import argparse
import asyncio
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))

from _common import machine  # noqa: E402


def loadavg() -> str:
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "?"


def cpu_seconds(pid: int) -> float:
    """User + system CPU seconds of process ``pid`` so far (/proc; clock-tick resolution)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def lawset_text(family: str, rules: int) -> str:
    from ddlc.lang import printer
    from ddlc.reason import families

    return printer.theory(families.build(family, *families.for_size(family, rules)))


async def _change_latency(client, doc: str, text: str, line: int, repeat: int, pause: float
                          ) -> tuple[list[float], list[float]]:
    """Seconds from an incremental didChange of ``line`` to that file's next publishDiagnostics, and
    the server's CPU seconds meanwhile."""
    from lsprotocol import types as t
    from test_lsp_client import edit

    original = text.split("\n")[line]
    times, cpu = [], []
    pid = client._server.pid
    for i in range(repeat):
        new = original + ("  # edit" if i % 2 == 0 else "")
        old = original + ("" if i % 2 == 0 else "  # edit")
        rng = t.Range(t.Position(line, 0), t.Position(line, len(old)))
        waiter = asyncio.ensure_future(client.wait_for_notification(t.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS))
        c0 = cpu_seconds(pid)
        t0 = time.perf_counter()
        edit(client, doc, rng, new, i + 2)
        await waiter
        times.append(time.perf_counter() - t0)
        cpu.append(cpu_seconds(pid) - c0)
        await asyncio.sleep(pause)
    return times, cpu


async def _request_latency(call, repeat: int) -> list[float]:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        got = await call()
        times.append(time.perf_counter() - t0)
        assert got, "the request found nothing"
    return times


def row(name: str, got: list[float] | tuple[list[float], list[float]], target_ms: float) -> str:
    times, cpu = got if isinstance(got, tuple) else (got, None)
    ms = sorted(x * 1000 for x in times)
    p90 = ms[min(len(ms) - 1, int(0.9 * len(ms)))]
    med = statistics.median(ms)
    ok = "yes" if med <= target_ms else "NO"
    c = f"{statistics.mean(cpu) * 1000:.0f}" if cpu else "-"
    return f"| {name} | {len(ms)} | {med:.1f} | {p90:.1f} | {ms[-1]:.1f} | {c} | {target_ms:g} | {ok} |"


async def main(args: argparse.Namespace) -> None:
    from lsprotocol import types as t
    from test_lsp_client import PAPER, diagnostics, open_doc, pos, start

    before = loadavg()
    rows = []
    with tempfile.TemporaryDirectory() as d:
        work = Path(d)
        client = await start(work, {"debounceMs": args.debounce})
        try:
            paper = work / "paper.ddl"
            text = PAPER.read_text(encoding="utf-8")
            paper.write_text(text, encoding="utf-8")
            doc = open_doc(client, paper)
            await diagnostics(client, doc, lambda ds: True)
            line = pos(text, "\nR4 > R2", 1).line
            rows.append(row("paper.ddl: diagnostics after a change", await _change_latency(
                client, doc, text, line, args.repeat, args.pause), 50))
            for family in args.families:
                big = lawset_text(family, args.rules)
                n = sum(1 for ln in big.split("\n") if ":" in ln)
                path = work / f"{family}.ddl"
                path.write_text(big, encoding="utf-8")
                doc = open_doc(client, path)
                await diagnostics(client, doc, lambda ds: True, timeout=120)
                mid = big.split("\n")[n // 2]
                rows.append(row(f"{family} ({n:,} rules): diagnostics after a change", await _change_latency(
                    client, doc, big, n // 2, max(3, args.repeat // 2), args.pause), 1000))
                label = mid.split(":")[0]
                lpos = pos(big, f"\n{label}:", 1)
                rows.append(row(f"{family}: hover on a rule label", await _request_latency(
                    lambda doc=doc, lpos=lpos: client.text_document_hover_async(
                        t.HoverParams(t.TextDocumentIdentifier(doc), lpos)), args.repeat * 2), 20))
                body = mid.split(":", 1)[1].strip().split(" ")[0].rstrip(",")
                bpos = pos(big, f"\n{mid}", 1 + mid.index(body)) if body and body[0].islower() else lpos
                rows.append(row(f"{family}: definition of a body predicate", await _request_latency(
                    lambda doc=doc, bpos=bpos: client.text_document_definition_async(
                        t.DefinitionParams(t.TextDocumentIdentifier(doc), bpos)), args.repeat * 2), 20))
                sups = [ln for ln in big.split("\n") if " > " in ln]
                if sups:
                    s = sups[len(sups) // 2]
                    spos = pos(big, f"\n{s}\n", 1 + s.index(">") + 2)
                    rows.append(row(f"{family}: definition of a superiority's label", await _request_latency(
                        lambda doc=doc, spos=spos: client.text_document_definition_async(
                            t.DefinitionParams(t.TextDocumentIdentifier(doc), spos)), args.repeat * 2), 20))
                    rows.append(row(f"{family}: hover on a superiority's label", await _request_latency(
                        lambda doc=doc, spos=spos: client.text_document_hover_async(
                            t.HoverParams(t.TextDocumentIdentifier(doc), spos)), args.repeat * 2), 20))
        finally:
            await client.shutdown_session()
            await client.stop()
    print(f"machine: {machine()}")
    print(f"server debounce: {args.debounce} ms; pause between edits: {args.pause} s")
    print(f"load average before: {before}; after: {loadavg()}")
    print()
    print("| measurement | n | median ms | p90 ms | max ms | server CPU ms | target ms | median within |")
    print("|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))


if __name__ == "__main__":
    try:
        import pytest_lsp  # noqa: F401
    except ImportError:
        sys.exit("bench_lsp.py needs pytest-lsp (pip install '.[test]')")
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--repeat", type=int, default=10, help="edits per file (requests: twice as many)")
    p.add_argument("--rules", type=int, default=10_000, help="size of the generated files")
    p.add_argument("--families", nargs="*", default=["chain", "levels", "dag"])
    p.add_argument("--debounce", type=int, default=100, help="the server's debounceMs")
    p.add_argument("--pause", type=float, default=0.15, help="seconds between edits (over the debounce)")
    asyncio.run(main(p.parse_args()))
