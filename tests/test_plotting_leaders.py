"""``leader_labels`` draws the leader lines where ``annotate``'s arrows were (docs/performance.md)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from mountopt.report.plotting import leader_labels, new_figure  # noqa: E402

# Labels above-right, below and left of their points; one 5 px from its point (closer than the
# two 3 px gaps: annotate leaves a 0.2 px stub), one on its point (annotate's clipping fails
# there and draws a stub across the text): those two get no line.
LABELS = [("1 lateral 99 %", (2.0, 1.0), (2.4, 1.6)), ("2 bounce", (5.0, 1.0), (5.0, 0.4)),
          ("10 powerplant roll about Y", (7.0, 2.0), (7.08, 2.02)),
          ("x", (3.0, 2.5), (1.0, 2.5)), ("on its point", (8.0, 0.5), (8.0, 0.5))]


def _axes():
    fig = new_figure((8.0, 4.0))
    ax = fig.add_subplot()
    ax.set_xlim(0.0, 10.0)
    ax.set_ylim(0.0, 3.0)
    return fig, ax


def test_leader_lines_match_annotate_arrows():
    fig, ax = _axes()
    arrows = [ax.annotate(t, xy, xytext=xt, fontsize=7, va="center",
                          arrowprops={"arrowstyle": "-", "color": "0.6", "linewidth": 0.5})
              for t, xy, xt in LABELS]
    fig.canvas.draw()
    expected = []
    for k in (0, 1, 3):
        paths, _ = arrows[k].arrow_patch._get_path_in_displaycoord()  # one path for style "-"
        expected.append(paths[0].vertices[[0, -1]])
    fig2, ax2 = _axes()
    leader_labels(ax2, LABELS, fontsize=7, va="center")
    fig2.canvas.draw()
    (collection,) = ax2.collections
    got = [ax2.transData.transform(s)[[0, -1]] for s in collection.get_segments()]
    assert len(got) == 3
    for ends, reference in zip(got, expected):
        # annotate clips and shrinks by bisection to 0.01 px (matplotlib.bezier); 0.05 px is
        # that with room for the round trip through data coordinates.
        np.testing.assert_allclose(ends, reference, atol=0.05)
    assert [t.get_text() for t in ax2.texts] == [t for t, _, _ in LABELS]


def test_no_labels_draw_nothing():
    fig, ax = _axes()
    leader_labels(ax, [], fontsize=7)
    assert not ax.collections and not ax.texts
