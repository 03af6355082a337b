"""``ddlc lsp`` end to end: a real LSP client (pytest-lsp) drives the server in a subprocess with
real protocol messages.  One server serves the module; each test opens its own documents."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

pytest.importorskip("pygls", reason="the lsp extra (pygls) is not installed")
pytest.importorskip("pytest_lsp", reason="pytest-lsp is not installed")

import pytest_asyncio  # noqa: E402
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from lsprotocol import types as t  # noqa: E402
from test_lsp_client import (  # noqa: E402
    PAPER,
    apply_edits,
    diagnostics,
    edit,
    open_doc,
    pos,
    replace_all,
    start,
    uri,
)

from ddlc.lang.syntax import MAX_LINE  # noqa: E402

pytestmark = pytest.mark.asyncio(loop_scope="module")

TEXT = PAPER.read_text(encoding="utf-8")
MAIN = 'include "paper.ddl"\n\nR11: sign(red) => [O] ~in_cell(4)\nR11 > R8\nR4 > R11\n'


@pytest.fixture(scope="module")
def work(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A workspace folder: a copy of the paper lawset, and a file that includes it."""
    d = tmp_path_factory.mktemp("ws")
    shutil.copy(PAPER, d / "paper.ddl")
    (d / "main.ddl").write_text(MAIN,
                                encoding="utf-8")
    return d


@pytest_asyncio.fixture(scope="module", loop_scope="module")
async def client(work: Path):
    c = await start(work)
    yield c
    await c.shutdown_session()
    await c.stop()


def _id(u: str) -> t.TextDocumentIdentifier:
    return t.TextDocumentIdentifier(uri=u)


async def test_open_edit_into_an_error_and_back(client, work: Path) -> None:
    doc = open_doc(client, work / "paper.ddl")
    assert await diagnostics(client, doc, lambda ds: True) == []  # the paper lawset is clean
    broken = TEXT.replace("\nR4 > R10\n", "\nR4 > R100\n")
    replace_all(client, doc, broken, 2)
    ds = await diagnostics(client, doc, lambda ds: len(ds) > 0)
    assert sorted(d.code for d in ds) == ["E102", "W201"]  # R4 > R10 gone: R4 and R10 now clash
    (d,) = [d for d in ds if d.code == "E102"]
    assert d.code == "E102" and d.severity == t.DiagnosticSeverity.Error
    assert "R100" in d.message and "did you mean 'R10'?" in d.message
    start_ = pos(broken, "\nR4 > R100", 6)
    assert d.range == t.Range(start_, t.Position(start_.line, start_.character + 4))
    # main.ddl, not open but in the workspace, includes paper.ddl: it gets the error on its include line
    (inc,) = await diagnostics(client, uri(work / "main.ddl"), lambda ds: len(ds) > 0)
    assert inc.code == "E102" and inc.range.start.line == 0 and "included lawset has 1 error" in inc.message
    # the did-you-mean quick fix repairs it
    actions = await client.text_document_code_action_async(t.CodeActionParams(
        text_document=_id(doc), range=d.range, context=t.CodeActionContext(diagnostics=[d])))
    fix = next(a for a in actions if a.title.startswith("Replace"))
    assert fix.title == "Replace 'R100' with 'R10'"
    fixed = apply_edits(broken, fix.edit.changes[doc])
    assert fixed == TEXT
    edit(client, doc, fix.edit.changes[doc][0].range, "R10", 3)  # an incremental change
    assert await diagnostics(client, doc, lambda ds: len(ds) == 0) == []
    assert await diagnostics(client, uri(work / "main.ddl"), lambda ds: len(ds) == 0) == []


async def test_warning_with_related_location_and_allow_action(client, work: Path) -> None:
    text = "pred a, b\ninput a\n\nr1: a => b\nr2: a => ~b\n"
    path = work / "w201.ddl"
    doc = open_doc(client, path, text)
    (d,) = await diagnostics(client, doc, lambda ds: len(ds) > 0)
    assert d.code == "W201" and d.severity == t.DiagnosticSeverity.Warning
    assert d.range.start == pos(text, "r2:")
    (rel,) = d.related_information
    assert rel.location.uri == doc and rel.location.range.start == pos(text, "r1:")
    actions = await client.text_document_code_action_async(t.CodeActionParams(
        text_document=_id(doc), range=d.range, context=t.CodeActionContext(diagnostics=[d])))
    allow = next(a for a in actions if "@allow" in a.title)
    new = apply_edits(text, allow.edit.changes[doc])
    assert new == "pred a, b\ninput a\n\nr1: a => b\n@allow W201\nr2: a => ~b\n"
    replace_all(client, doc, new, 2)
    assert await diagnostics(client, doc, lambda ds: len(ds) == 0) == []
    # a rule with an @allow line already: the code is added to it
    text = "pred b, c\n\n@allow W201\nr1: c => b\n"
    doc = open_doc(client, work / "w202.ddl", text)
    (d,) = await diagnostics(client, doc, lambda ds: len(ds) > 0)
    assert d.code == "W202"
    actions = await client.text_document_code_action_async(t.CodeActionParams(
        text_document=_id(doc), range=d.range, context=t.CodeActionContext(diagnostics=[d])))
    allow = next(a for a in actions if "@allow" in a.title)
    assert apply_edits(text, allow.edit.changes[doc]) == "pred b, c\n\n@allow W201 W202\nr1: c => b\n"


async def test_hover_rule_and_predicate(client, work: Path) -> None:
    doc = open_doc(client, work / "paper.ddl")
    h = await client.text_document_hover_async(t.HoverParams(_id(doc), pos(TEXT, "\nR4 > R2", 1)))
    text = h.contents.value
    assert "R4: sign(green) => [P] in_cell(4)" in text
    assert "green_licence" in text and "A green sign permits the centre cell." in text
    assert "superior to: R2, R10" in text
    assert "opposing conclusions with:" in text and "R2" in text.split("opposing conclusions with:")[1]
    h = await client.text_document_hover_async(t.HoverParams(_id(doc), pos(TEXT, "\nR4 > R2", 6)))
    assert "inferior to: R4" in h.contents.value
    h = await client.text_document_hover_async(t.HoverParams(_id(doc), pos(TEXT, "~in_cell(4)", 3)))
    text = h.contents.value
    assert "input in_cell(cell)" in text and "`cell` = 0..8" in text and "~in_cell(4)" in text
    h = await client.text_document_hover_async(t.HoverParams(_id(doc), pos(TEXT, "sign(red)", 1)))
    assert "{white, yellow, green, red}" in h.contents.value
    h = await client.text_document_hover_async(t.HoverParams(_id(doc), pos(TEXT, "sign(colour)", 6)))
    assert h.contents.value == "**domain** `colour` = {white, yellow, green, red}"


async def test_definition(client, work: Path) -> None:
    doc = open_doc(client, work / "paper.ddl")
    (loc,) = await client.text_document_definition_async(t.DefinitionParams(
        _id(doc), pos(TEXT, "\nR4 > R10", 6)))
    assert loc.uri == doc and loc.range.start == pos(TEXT, "R10: cube")
    (loc,) = await client.text_document_definition_async(t.DefinitionParams(
        _id(doc), pos(TEXT, "(x) exit_cell(4)", 5)))
    assert loc.range.start == pos(TEXT, "exit_cell(cell)")
    (loc,) = await client.text_document_definition_async(t.DefinitionParams(
        _id(doc), pos(TEXT, "in_cell(cell)", 9)))
    assert loc.range.start == pos(TEXT, "domain cell", 7)  # a domain name -> its domain line
    # an undeclared predicate: the rules that conclude it
    got = await client.text_document_definition_async(t.DefinitionParams(
        _id(doc), pos(TEXT, "R7: in_yellow_cell", 4)))
    want = [pos(TEXT, "[O] in_yellow_cell", 4), pos(TEXT, "=> in_yellow_cell", 3)]
    assert sorted((x.range.start.line, x.range.start.character) for x in got) == [(p.line, p.character)
                                                                                  for p in want]
    main = open_doc(client, work / "main.ddl")
    main_text = (work / "main.ddl").read_text()
    (loc,) = await client.text_document_definition_async(t.DefinitionParams(
        _id(main), pos(main_text, "R8")))
    assert loc.uri == uri(work / "paper.ddl") and loc.range.start == pos(TEXT, "R8: goal")
    (loc,) = await client.text_document_definition_async(t.DefinitionParams(
        _id(main), pos(main_text, "paper")))
    assert loc.uri == uri(work / "paper.ddl")


async def test_references_and_rename(client, work: Path) -> None:
    doc = open_doc(client, work / "paper.ddl")
    expect = {(i, m.start()) for i, line in enumerate(TEXT.split("\n")) for m in re.finditer(r"\bR4\b", line)
              if not line.startswith("#")}
    refs = await client.text_document_references_async(t.ReferenceParams(
        text_document=_id(doc), position=pos(TEXT, "R4:"),
        context=t.ReferenceContext(include_declaration=True)))
    assert {(r.range.start.line, r.range.start.character) for r in refs if r.uri == doc} == expect
    # main.ddl includes the paper lawset: its "R4 > R11" is a reference too
    assert {(r.range.start.line, r.range.start.character) for r in refs if r.uri != doc} == {
        (pos(MAIN, "R4 > R11").line, 0)}
    ws = await client.text_document_rename_async(t.RenameParams(
        text_document=_id(doc), position=pos(TEXT, "\nR4 > R2", 1), new_name="R4x"))
    renamed = apply_edits(TEXT, ws.changes[doc])
    assert renamed == re.sub(r"^R4\b", "R4x", TEXT, flags=re.M)  # comments keep "R4"
    assert set(ws.changes) == {doc, uri(work / "main.ddl")}
    for bad, why in (("4x", "a rule label is a name"), ("R2", "a rule of that label exists")):
        with pytest.raises(Exception, match=f"cannot rename to '{bad}': {why}"):
            await client.text_document_rename_async(t.RenameParams(
                text_document=_id(doc), position=pos(TEXT, "\nR4 > R2", 1), new_name=bad))


async def test_rename_across_an_include(client, work: Path) -> None:
    main_text = (work / "main.ddl").read_text()
    main = open_doc(client, work / "main.ddl")
    await diagnostics(client, main, lambda ds: True)
    ws = await client.text_document_rename_async(t.RenameParams(
        text_document=_id(main), position=pos(main_text, "in_cell"), new_name="in_box"))
    paper = uri(work / "paper.ddl")
    assert set(ws.changes) == {main, paper}
    new_paper = apply_edits(TEXT, ws.changes[paper])
    code = [ln for ln in TEXT.split("\n") if not ln.startswith(("#", "@"))]
    assert new_paper.count("in_box") == sum(len(re.findall(r"\bin_cell\b", ln)) for ln in code) > 0
    assert [ln for ln in new_paper.split("\n") if ln.startswith("#")] == [
        ln for ln in TEXT.split("\n") if ln.startswith("#")]  # comments are not renamed
    assert apply_edits(main_text, ws.changes[main]).count("in_box") == 1


async def test_includer_gets_diagnostics_of_a_broken_include(client, work: Path) -> None:
    main = open_doc(client, work / "main.ddl")
    assert await diagnostics(client, main, lambda ds: True) == []
    paper = open_doc(client, work / "paper.ddl")
    await diagnostics(client, paper, lambda ds: True)
    broken = TEXT.replace("R8: goal_cell(N)", "R8: goal_cell(N")
    replace_all(client, paper, broken, 2)
    ds = await diagnostics(client, main, lambda ds: len(ds) > 0)
    (inc,) = [d for d in ds if d.range.start.line == 0]  # on the include line
    assert inc.code == "E001" and "included lawset has 1 error" in inc.message
    assert inc.related_information[0].location.uri == paper
    assert inc.related_information[0].location.range.start.line == pos(broken, "R8: goal").line
    # and R8, gone with the syntax error, is now an unknown rule in main.ddl's "R11 > R8"
    assert any(d.code == "E102" and d.range.start == pos(MAIN, "R8") for d in ds)
    replace_all(client, paper, TEXT, 3)
    assert await diagnostics(client, main, lambda ds: len(ds) == 0) == []


async def test_formatting(client, work: Path) -> None:
    messy = "domain  d = 1..3\ninput   p(d)\nr1 :   p(1)=>  [O]   q   # why\n"
    doc = open_doc(client, work / "messy.ddl", messy)
    edits = await client.text_document_formatting_async(t.DocumentFormattingParams(
        text_document=_id(doc), options=t.FormattingOptions(tab_size=4, insert_spaces=True)))
    assert apply_edits(messy, edits) == "domain d = 1..3\ninput p(d)\nr1: p(1) => [O] q  # why\n"
    bad = open_doc(client, work / "bad.ddl", "r1: => =>\n")
    assert await client.text_document_formatting_async(t.DocumentFormattingParams(
        text_document=_id(bad), options=t.FormattingOptions(tab_size=4, insert_spaces=True))) in ([], ())


async def test_completion(client, work: Path) -> None:
    text = TEXT + "R4 > \nR12: sign(\nR13: \n"
    doc = open_doc(client, work / "paper.ddl", text, version=10)
    lines = text.split("\n")
    n = len(lines)

    async def labels(line: int) -> set[str]:
        got = await client.text_document_completion_async(t.CompletionParams(
            _id(doc), t.Position(line, len(lines[line]))))
        return {i.label for i in got.items}

    rules = set(re.findall(r"^(R\w+):", TEXT, flags=re.M))
    assert await labels(n - 4) == rules
    assert await labels(n - 3) == {"white", "yellow", "green", "red"}
    preds = await labels(n - 2)
    assert {"cube", "sign", "in_cell", "exit_cell", "moving", "in_yellow_cell"} <= preds
    replace_all(client, doc, TEXT, 11)


async def test_symbols(client, work: Path) -> None:
    doc = open_doc(client, work / "paper.ddl")
    syms = await client.text_document_document_symbol_async(t.DocumentSymbolParams(_id(doc)))
    names = {s.name for s in syms}
    assert set(re.findall(r"^(R\w+):", TEXT, flags=re.M)) <= names
    assert {"cell", "colour", "in_cell(cell)", "exit_cell(cell)"} <= names
    found = await client.workspace_symbol_async(t.WorkspaceSymbolParams(query="R1"))
    assert {s.name for s in found} >= {"R1", "R10", "R11"}  # R11 is in main.ddl


async def test_reason_request(client, work: Path) -> None:
    doc = open_doc(client, work / "paper.ddl")
    got = await client.protocol.send_request_async("ddlc/reason", {"uri": doc, "facts": ["cube"]})
    concl = {(c.tag, c.literal) for c in got.conclusions}
    assert ("+d", "[O]~in_cell(4)") in concl and ("+D", "cube") in concl
    assert {c.tag for c in got.conclusions} == {"+D", "+d"}  # the proved tags, as `ddlc reason` prints
    assert next(c.rule for c in got.conclusions if c.literal == "[O]~in_cell(4)") in ("R2", "R10")
    every = await client.protocol.send_request_async("ddlc/reason",
                                                     {"uri": doc, "facts": ["cube"], "all": True})
    assert {c.tag for c in every.conclusions} == {"+D", "-D", "+d", "-d"}
    got = await client.protocol.send_request_async("ddlc/reason",
                                                   {"uri": doc, "facts": ["cube", "sign(green)"]})
    concl = {(c.tag, c.literal) for c in got.conclusions}
    assert ("+d", "[P]in_cell(4)") in concl and ("+d", "[O]~in_cell(4)") not in concl
    with pytest.raises(Exception, match="cannot read literal"):
        await client.protocol.send_request_async("ddlc/reason", {"uri": doc, "facts": ["sign(("]})


async def test_limits_give_clean_diagnostics(client, work: Path) -> None:
    long = "r1: " + ", ".join(f"a{i}" for i in range(MAX_LINE // 4)) + " => b\n"
    doc = open_doc(client, work / "long.ddl", long)
    (d,) = await diagnostics(client, doc, lambda ds: len(ds) > 0)
    assert d.code == "E001" and "limit is" in d.message
    doc = open_doc(client, work / "huge_domain.ddl", "domain n = 0..1000000000\npred p(n)\nr1: p(X) => q\n")
    ds = await diagnostics(client, doc, lambda ds: len(ds) > 0)
    assert any(d.code == "E117" for d in ds)
    h = await client.text_document_hover_async(t.HoverParams(_id(doc), t.Position(2, 5)))
    assert "predicate p" in h.contents.value  # still answering


async def test_file_over_the_size_limit(work: Path) -> None:
    c = await start(work, {"maxFileBytes": 1000}, args=("--stdio",))  # as VS Code starts it
    try:
        doc = open_doc(c, work / "big.ddl", ">> a\n" * 1000)
        (d,) = await diagnostics(c, doc, lambda ds: len(ds) > 0)
        assert d.code == "E002" and "5,000 bytes; the limit is 1,000" in d.message
    finally:
        await c.shutdown_session()
        await c.stop()
    assert c._server.returncode == 0  # a clean shutdown and exit


_EDIT = st.tuples(st.integers(0, 10**6), st.integers(0, 12),
                  st.text(alphabet=st.sampled_from(list("R4>=~[O]()(x),: \n#@\"abc0-⇒¬😀")), max_size=8))


def _position(text: str, offset: int) -> t.Position:
    """The LSP position (UTF-16 code units) of a code-point offset."""
    line = text.count("\n", 0, offset)
    start = text.rfind("\n", 0, offset) + 1
    return t.Position(line, len(text[start:offset].encode("utf-16-le")) // 2)


@settings(max_examples=8, deadline=None, suppress_health_check=list(HealthCheck))
@given(edits=st.lists(_EDIT, min_size=1, max_size=4), probe=st.integers(0, 10**6))
async def test_random_edits_keep_it_answering(client, work: Path, edits, probe: int) -> None:
    """Incremental edits at random places (astral characters included: UTF-16 positions), then
    every kind of request at a random place: each gets an answer, never an error."""
    doc = open_doc(client, work / "fuzz.ddl", TEXT)
    text = TEXT
    for i, (at, cut, ins) in enumerate(edits, start=2):
        at = at % (len(text) + 1)
        end = min(at + cut, len(text))
        edit(client, doc, t.Range(_position(text, at), _position(text, end)), ins, i)
        text = text[:at] + ins + text[end:]
    ds = await diagnostics(client, doc, lambda ds: True)
    assert all(d.range.start.line <= text.count("\n") for d in ds)
    here = _position(text, probe % (len(text) + 1))
    h = await client.text_document_hover_async(t.HoverParams(_id(doc), here))
    assert h is None or h.contents.value
    assert isinstance(await client.text_document_definition_async(t.DefinitionParams(_id(doc), here)), list)
    await client.text_document_references_async(t.ReferenceParams(
        text_document=_id(doc), position=here, context=t.ReferenceContext(include_declaration=True)))
    await client.text_document_completion_async(t.CompletionParams(_id(doc), here))
    syms = await client.text_document_document_symbol_async(t.DocumentSymbolParams(_id(doc)))
    assert isinstance(syms, list)
    await client.text_document_formatting_async(t.DocumentFormattingParams(
        text_document=_id(doc), options=t.FormattingOptions(tab_size=4, insert_spaces=True)))
