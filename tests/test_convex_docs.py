"""docs/convex.md: its Python examples run and print what the page shows.

The page's blocks are run the way tests/test_docs_examples.py runs docs/api.md (its helpers are
reused): in order, in one namespace, from the repository root, each compared exactly with the
```text block that follows it.
"""

from __future__ import annotations

import contextlib
import io

from test_docs_examples import _examples, _normalise


def test_convex_page_examples_print_what_the_page_shows(repo_root, monkeypatch):
    monkeypatch.chdir(repo_root)
    examples = _examples((repo_root / "docs" / "convex.md").read_text(encoding="utf-8"))
    assert len(examples) == 2 and all(expected is not None for _, expected in examples)
    namespace: dict = {"__name__": "docs_convex"}
    for number, (source, expected) in enumerate(examples, start=1):
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            exec(compile(source, f"docs/convex.md block {number}", "exec"), namespace)
        assert _normalise(out.getvalue()) == _normalise(expected), f"docs/convex.md block {number}"
    # The one-line message quoted on the page is the one the example produces.
    page = " ".join((repo_root / "docs" / "convex.md").read_text(encoding="utf-8").split())
    assert " ".join(namespace["result"].message.split()) in page.replace("`", "")
