"""The sensitivity figure of ``mountopt tolerance --plot`` (the Altair sensitivity study)."""

from __future__ import annotations

import io

import numpy as np

__all__ = ["sensitivity_figure"]


def _heat(ax, data, columns, rows, title, label, diverging: bool):
    """One annotated heat map on ``ax``."""
    import matplotlib.pyplot as plt

    top = float(np.nanmax(np.abs(data))) if np.isfinite(data).any() else 1.0
    top = top or 1.0
    kw = dict(cmap="RdBu_r", vmin=-top, vmax=top) if diverging else dict(
        cmap="viridis", vmin=0.0, vmax=max(0.5, top))
    im = ax.imshow(data, aspect="auto", **kw)
    ax.set_xticks(range(data.shape[1]), columns, fontsize=7)
    ax.set_yticks(range(len(rows)), rows, fontsize=7)
    for (i, j), v in np.ndenumerate(data):
        shade = abs(v) / top if diverging else v / max(0.5, top)
        ax.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=6,
                color="white" if (shade > 0.6 if diverging else shade < 0.5) else "black")
    plt.colorbar(im, ax=ax, label=label)
    ax.set_title(title, fontsize=9)


def sensitivity_figure(sens, mount_names, path) -> None:
    """Three heat maps over the mount rates (rows): the frequencies ``(k/f) ∂f/∂k`` [%/%],
    the KED purities [percentage points per %] and the TRA residual (×100) and misalignment
    [deg per %], all exact (:func:`mountopt.robust.sensitivity.sensitivities`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(mount_names)
    rows = [f"{m} k_{a}" for m in mount_names for a in "uvw"]
    modes = [f"{r + 1} {lab}\n{f:.2f} Hz".replace(" about ", "\nabout ")
             for r, (lab, f) in enumerate(zip(sens.labels, sens.frequencies_hz))]
    fig, axes = plt.subplots(1, 3, figsize=(16.0, 0.35 * len(rows) + 2.2),
                             gridspec_kw={"width_ratios": [6, 6, 2.4]})
    _heat(axes[0], sens.rate_percent_per_percent.reshape(3 * n, -1), modes, rows,
          "grounded frequencies", "(k/f) ∂f/∂k  [% per %]", diverging=False)
    _heat(axes[1], sens.purity_per_unit[:, 0:3].reshape(3 * n, -1), modes, rows,
          "KED purity (label dof's share)", "∂purity  [points per %]", diverging=True)
    tra = np.stack([100.0 * sens.residual_per_unit[:, 0:3].ravel(),
                    sens.misalignment_per_unit[:, 0:3].ravel()], axis=1)
    _heat(axes[2], tra, ["ρ ×100", "misalign.\n[deg]"], rows,
          f"TRA (ρ = {sens.tra_residual:.3f}, {sens.misalignment_deg:.2f}°)", "per %",
          diverging=True)
    fig.suptitle("exact sensitivities to the mount rates (positions and angles: the CSV tables)",
                 fontsize=10)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    from ..io.atomic import write_bytes_atomic

    write_bytes_atomic(path, buf.getvalue())
