"""The shipped data is found from any directory (in a wheel it lives in ddlc/_data)."""

from __future__ import annotations

import subprocess
import sys

from ddlc.resources import data_dir, data_path


def test_data_folders_exist():
    for kind in ("grammars", "lawsets", "interpretations", "sim"):
        assert data_dir(kind).is_dir(), kind
    assert data_path("grammars", "ddl.lark").is_file()
    assert data_path("lawsets", "paper.ddl").is_file()


def test_installed_package_finds_its_data_from_another_directory(tmp_path):
    code = ("import ddlc, ddlc.resources as r; "
            "law = ddlc.load_lawset('paper.ddl'); "
            "print(ddlc.__file__); print(r.data_path('grammars', 'ddl.lark')); print(len(law.theory.rules))")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True)
    if out.returncode != 0 and "No module named 'ddlc'" in out.stderr:
        import pytest

        pytest.skip("ddlc is not installed in this interpreter (running from a source tree)")
    assert out.returncode == 0, out.stderr
    pkg, grammar, n = out.stdout.split()
    assert grammar.endswith("ddl.lark") and int(n) == 27
