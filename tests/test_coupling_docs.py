"""docs/coupling.md stays true: its example runs and prints what it says, its tables list
every key the code writes and reads."""

from __future__ import annotations

import contextlib
import io

import pytest

from mountopt.coupling import analyze_coupling
from mountopt.coupling.settings import DEFAULTS
from mountopt.io.problem_file import load_problem


@pytest.fixture(scope="module")
def doc(repo_root):
    return (repo_root / "docs" / "coupling.md").read_text(encoding="utf-8")


def _fences(doc):
    """(language, text) of every fenced block, in order."""
    blocks, language, lines = [], None, []
    for line in doc.splitlines(keepends=True):
        if line.startswith("```"):
            if language is None:
                language, lines = line[3:].strip(), []
            else:
                blocks.append((language, "".join(lines)))
                language = None
        elif language is not None:
            lines.append(line)
    return blocks


def test_python_example_prints_what_the_doc_says(doc, repo_root, monkeypatch):
    monkeypatch.chdir(repo_root)
    fences = _fences(doc)
    python = [text for language, text in fences if language == "python"]
    first = next(i for i, (language, _) in enumerate(fences) if language == "python")
    expected = fences[first + 1][1]  # the plain block right after the example: its output
    namespace: dict = {}
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        for block in python:
            exec(compile(block, "docs/coupling.md", "exec"), namespace)  # noqa: S102
    assert out.getvalue() == expected


def _keys(document, prefix=""):
    for key, value in document.items():
        yield prefix + key
        if isinstance(value, dict) and key not in ("settings", "excitation"):
            yield from _keys(value, f"{prefix}{key}.")


def test_every_json_key_is_documented(doc, repo_root):
    sweep = analyze_coupling(load_problem(repo_root / "problems/demo-4cyl-chassis.toml"),
                             {"points": 3})
    table = doc.split("## `coupling.json`", 1)[1].split("\n## ", 1)[0]
    for key in _keys(sweep.to_dict()):
        if key.startswith("at_excitation."):
            continue  # documented as "the same keys at the excitation's frequency"
        leaf = key.rsplit(".", 1)[-1]
        if leaf in ("amplitude", "phase_deg"):
            continue  # the documented complex-quantity convention
        assert f"`{key}`" in table or (f"`{leaf}`" in table and key.split(".")[0] in table), key


def test_every_setting_is_documented(doc):
    table = doc.split("### `[analysis]`", 1)[1].split("###", 1)[0]
    for key in DEFAULTS:
        assert f"| `{key}` |" in table, key
