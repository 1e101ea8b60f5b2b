"""The sensitivity figure of ``mountopt tolerance --plot`` (the Altair sensitivity study)."""

from __future__ import annotations

import io

import numpy as np

__all__ = ["sensitivity_figure"]


def sensitivity_figure(sens, mount_names, path) -> None:
    """A heat map of ``(k/f) ∂f/∂k`` [%/%]: rows mount rates, columns grounded modes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = sens.rate_percent_per_percent.reshape(-1, sens.rate_percent_per_percent.shape[-1])
    rows = [f"{m} k_{a}" for m in mount_names for a in "uvw"]
    fig, ax = plt.subplots(figsize=(7.0, 0.35 * len(rows) + 1.5))
    im = ax.imshow(data, cmap="viridis", vmin=0.0, vmax=max(0.5, float(np.max(data))))
    ax.set_xticks(range(data.shape[1]),
                  [f"mode {r + 1}\n{f:.2f} Hz" for r, f in enumerate(sens.frequencies_hz)])
    ax.set_yticks(range(len(rows)), rows)
    for (i, j), v in np.ndenumerate(data):
        ax.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=7,
                color="white" if v < 0.25 else "black")
    fig.colorbar(im, ax=ax, label="(k/f) ∂f/∂k  [% per %]")
    ax.set_title("grounded frequencies: sensitivity to mount rates")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    plt.close(fig)
    from ..io.atomic import write_bytes_atomic

    write_bytes_atomic(path, buf.getvalue())
