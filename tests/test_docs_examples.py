"""The documentation's examples run, and print what the documentation says they print.

* ``docs/api.md``, ``docs/paper-deviations.md``, ``docs/loads.md`` and ``docs/pareto.md``: every
  ```python block is executed in order, in one namespace per page, from the repository root.
  When a block is followed directly by a ```text block, that block is the expected standard
  output, compared exactly (after stripping trailing spaces).
* ``docs/problem-format.md``: the annotated example is a valid problem file.
"""

from __future__ import annotations

import contextlib
import io
import re

import numpy as np
import pytest

import mountopt

FENCE = re.compile(r"```(\w+)\n(.*?)```", re.S)


def _examples(text: str) -> list[tuple[str, str | None]]:
    """(python source, expected output or None) for each python block of a page."""
    blocks = [(m.group(1), m.group(2), m.start(), m.end()) for m in FENCE.finditer(text)]
    examples = []
    for i, (lang, body, _, end) in enumerate(blocks):
        if lang != "python":
            continue
        expected = None
        if i + 1 < len(blocks):
            next_lang, next_body, next_start, _ = blocks[i + 1]
            if next_lang == "text" and text[end:next_start].strip() == "":
                expected = next_body
        examples.append((body, expected))
    return examples


def _normalise(output: str) -> str:
    return "\n".join(line.rstrip() for line in output.strip("\n").splitlines())


@pytest.mark.parametrize("page", ["api.md", "paper-deviations.md", "loads.md", "pareto.md"])
def test_python_blocks_run_and_print_what_the_page_shows(page, repo_root, monkeypatch):
    monkeypatch.chdir(repo_root)  # the examples use paths relative to the repository root
    examples = _examples((repo_root / "docs" / page).read_text(encoding="utf-8"))
    assert examples, f"no python example in docs/{page}"
    namespace: dict = {"__name__": f"docs_{page}"}
    for number, (source, expected) in enumerate(examples, start=1):
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            exec(compile(source, f"docs/{page} block {number}", "exec"), namespace)
        if expected is not None:
            assert _normalise(out.getvalue()) == _normalise(expected), f"docs/{page} block {number}"


def test_problem_format_example_is_a_valid_problem(repo_root, paper_problem_path, tmp_path):
    text = (repo_root / "docs" / "problem-format.md").read_text(encoding="utf-8")
    toml_blocks = [body for lang, body in FENCE.findall(text) if lang == "toml"]
    assert len(toml_blocks) == 1
    path = tmp_path / "annotated.toml"
    path.write_text(toml_blocks[0], encoding="utf-8")
    problem = mountopt.load_problem(path)
    vehicle = problem.vehicle
    assert vehicle.name == "six-on-a-chassis" and len(vehicle.chassis.suspensions) == 4
    assert vehicle.mount("3").euler_sequence == "ZYX" and vehicle.mount("4").euler_angles is None
    result = mountopt.analyze(problem)
    assert list(result.systems) == ["grounded", "blocked_chassis", "coupled"]
    # The page says: mounts 3 and 4 are the paper's orientation written two other ways, so the
    # grounded frequencies are the 6-cylinder's (equal rotations to round-off, ~1e-15).
    paper = mountopt.analyze(mountopt.load_problem(paper_problem_path("6cyl")))
    np.testing.assert_allclose(result.grounded.frequencies_hz, paper.grounded.frequencies_hz,
                               rtol=1e-12)
