"""A self-contained HTML report of ``analyze`` and ``solve`` (``--html``), plotly inlined.

One file that opens offline: plotly.js is embedded once (no CDN, no MathJax, no web fonts), each
figure is a ``<div class="plotly-graph-div">`` drawn by an inline script. It holds the tables
(modes, energy, decoupling), the mode map, interactive FRFs (translations and rotations on
separate axes), transmitted mount forces and chassis acceleration, and an animated 3-D view of
every grounded mode shape (play / pause, a slider over the phase). plotly is the optional extra
``report`` (``pip install 'mountopt[report]'``); without it ``--html`` is refused before any
work with a one-line message. Documented in ``docs/figures.md``; tested in a real browser
(headless Chromium) by ``tests/test_html_browser.py``.
"""

from __future__ import annotations

import html as _html

import numpy as np

from ..conventions import DOF_SYMBOLS
from ..errors import MountoptError

__all__ = ["require_plotly", "analysis_html", "solve_html"]

ANIMATION_FRAMES = 16
"""Frames per period of the mode-shape animation."""


def require_plotly():
    """The plotly module, or a one-line :class:`MountoptError` saying how to install it."""
    try:
        import plotly  # noqa: F401
        import plotly.graph_objects as go
    except ImportError:
        raise MountoptError("--html needs plotly, which is not installed: "
                            "pip install 'mountopt[report]' (or pip install plotly)") from None
    return go


def _table_html(table) -> str:
    from .tables import cell

    head = "".join(f"<th>{_html.escape(h)}</th>" for h in table.headers())
    body = "".join("<tr>" + "".join(f"<td>{_html.escape(cell(v))}</td>" for v in row) + "</tr>"
                   for row in table.rows)
    return (f"<h3>{_html.escape(table.title)}</h3><table><thead><tr>{head}</tr></thead>"
            f"<tbody>{body}</tbody></table>")


def _div(fig, div_id: str) -> str:
    import plotly.io as pio

    return pio.to_html(fig, full_html=False, include_plotlyjs=False, div_id=div_id,
                       include_mathjax=False, config={"displaylogo": False, "responsive": True})


def _mode_map(go, analysis, settings, design):
    from ..analysis.decoupling import coincident_modes
    from .engineer_figures import SYSTEM_TITLES, design_bands

    fig = go.Figure()
    names = list(analysis.systems)
    for name, modal in analysis.systems.items():
        groups = {i: g for g in coincident_modes(modal) for i in g.indices}
        text = [f"mode {i + 1}: coincides with " + "+".join(str(j + 1) for j in groups[i].indices
                                                            if j != i)
                if i in groups else f"mode {i + 1}: {label}, {share:.1f} % pure"
                for i, (label, share) in enumerate(zip(modal.labels,
                                                       modal.dominant_energy_percent))]
        fig.add_trace(go.Scatter(
            x=modal.frequencies_hz.tolist(), y=[SYSTEM_TITLES[name]] * modal.frequencies_hz.size,
            mode="markers", name=SYSTEM_TITLES[name], text=text,
            hovertemplate="%{text}<br>%{x:.3f} Hz<extra></extra>",
            marker={"size": 13, "color": modal.dominant_energy_percent.tolist(),
                    "colorscale": "RdYlGn", "cmin": 50, "cmax": 100,
                    "line": {"width": 1, "color": "black"},
                    "colorbar": {"title": "purity [%]"} if name == names[0] else None,
                    "showscale": name == names[0]}))
    lo, hi = settings.wheel_hop_hz
    fig.add_vrect(x0=lo, x1=hi, fillcolor="grey", opacity=0.2, line_width=0,
                  annotation_text="wheel hop", annotation_position="top left")
    if settings.firing_hz is not None:
        fig.add_vline(x=settings.firing_hz, line_color="red",
                      annotation_text=f"idle firing {settings.firing_hz:.3g} Hz")
        fig.add_vline(x=settings.isolation_limit_hz, line_color="red", line_dash="dash",
                      annotation_text=f"f/√2 = {settings.isolation_limit_hz:.3g} Hz",
                      annotation_position="bottom right")
    for system, what, fmin, fmax, _ in design_bands(design):
        if system in analysis.systems:
            top = fmax if np.isfinite(fmax) else fmin + 50.0
            fig.add_trace(go.Scatter(x=[fmin, top], y=[SYSTEM_TITLES[system]] * 2,
                                     mode="lines", line={"width": 18, "color": "rgba(0,128,0,0.2)"},
                                     name=f"band: {what or 'all modes'} {fmin:g}–{fmax:g} Hz"))
    fig.update_layout(title="Mode map (marker colour: purity, the dominant energy share)",
                      xaxis_title="frequency [Hz]", height=460, margin={"l": 160},
                      legend={"orientation": "h", "y": -0.25})
    return fig


def _frf(go, frequencies_hz, responses: dict, title: str):
    from plotly.subplots import make_subplots

    fig = make_subplots(rows=1, cols=2, subplot_titles=("translations of G [m]", "rotations [rad]"))
    dash = ("solid", "dash", "dot")
    for k, (name, q) in enumerate(responses.items()):
        for dof in range(6):
            fig.add_trace(go.Scatter(x=list(frequencies_hz), y=np.abs(q[:, dof]).tolist(),
                                     name=f"{DOF_SYMBOLS[dof]} ({name})",
                                     line={"dash": dash[k % 3]}),
                          row=1, col=1 if dof < 3 else 2)
    fig.update_yaxes(type="log", exponentformat="e")
    fig.update_xaxes(title_text="frequency [Hz]", type="log")
    fig.update_layout(title=title, height=460)
    return fig


def _transmitted(go, frequencies_hz, responses: dict, mount_names):
    from plotly.subplots import make_subplots

    has_chassis = any(r["chassis_acceleration"] is not None for r in responses.values())
    fig = make_subplots(rows=1, cols=2, subplot_titles=(
        "mount forces |f_i| [N]", "chassis CG acceleration [m/s²]" if has_chassis
        else "no [chassis]: no chassis acceleration"))
    dash = ("solid", "dash")
    for k, (name, r) in enumerate(responses.items()):
        for i, mount in enumerate(mount_names):
            fig.add_trace(go.Scatter(x=list(frequencies_hz),
                                     y=np.linalg.norm(r["forces"][:, i, :], axis=1).tolist(),
                                     name=f"{mount} ({name})", line={"dash": dash[k % 2]}),
                          row=1, col=1)
        if r["chassis_acceleration"] is not None:
            for j, axis in enumerate("XYZ"):
                fig.add_trace(go.Scatter(x=list(frequencies_hz),
                                         y=np.abs(r["chassis_acceleration"][:, j]).tolist(),
                                         name=f"a_{axis} ({name})", line={"dash": dash[k % 2]}),
                              row=1, col=2)
    fig.update_yaxes(type="log", exponentformat="e")
    fig.update_xaxes(title_text="frequency [Hz]", type="log")
    fig.update_layout(title="Under a 1 N·m crank torque", height=460)
    return fig


def _mode_animation(go, analysis, index: int):
    from ..analysis.decoupling import coincident_modes
    from .engineer_figures import _box_edges, equivalent_box

    vehicle = analysis.vehicle
    body = vehicle.powerplant
    modal = analysis.grounded
    half, axes = equivalent_box(body.mass, body.inertia)
    points = np.array([m.position for m in vehicle.mounts] + [body.cg])
    reach = max(float(np.ptp(points, axis=0).max()), 2.0 * float(half.max()), 1e-3)
    q = modal.shapes[:, index]
    corners = np.array([c for e in _box_edges(body.cg, half, axes) for c in e])
    moved = q[:3] + np.cross(q[3:], corners - body.cg)
    scale = 0.15 * reach / max(float(np.linalg.norm(moved, axis=1).max()), 1e-300)

    def edges_xyz(amplitude):
        xs, ys, zs = [], [], []
        for a, b in _box_edges(body.cg, half, axes, amplitude * scale * q, body.cg):
            for v in (a, b):
                xs.append(1e3 * v[0])
                ys.append(1e3 * v[1])
                zs.append(1e3 * v[2])
            xs.append(None)
            ys.append(None)
            zs.append(None)
        return xs, ys, zs

    rest = edges_xyz(0.0)
    traces = [go.Scatter3d(x=rest[0], y=rest[1], z=rest[2], mode="lines", name="at rest",
                           line={"color": "grey", "width": 2})]
    mounts = np.array([m.position for m in vehicle.mounts]) * 1e3
    traces.append(go.Scatter3d(x=mounts[:, 0].tolist(), y=mounts[:, 1].tolist(),
                               z=mounts[:, 2].tolist(), mode="markers+text",
                               text=[m.name for m in vehicle.mounts], name="mounts",
                               marker={"size": 5, "color": "purple", "symbol": "square"}))
    traces.append(go.Scatter3d(x=[1e3 * body.cg[0]], y=[1e3 * body.cg[1]], z=[1e3 * body.cg[2]],
                               mode="markers", name="G (CG)", marker={"size": 5, "color": "black"}))
    d = analysis.decoupling
    for screw, colour, name, dash in ((d.tra, "orange", "TRA", "solid"),
                                      (d.etra, "darkturquoise", "eTRA", "dash")):
        if screw is not None:
            ends = np.array([screw.point - 1.2 * reach * screw.direction,
                             screw.point + 1.2 * reach * screw.direction]) * 1e3
            traces.append(go.Scatter3d(x=ends[:, 0].tolist(), y=ends[:, 1].tolist(),
                                       z=ends[:, 2].tolist(), mode="lines", name=name,
                                       line={"color": colour, "width": 5, "dash": dash}))
    moving = len(traces)
    first = edges_xyz(1.0)
    traces.append(go.Scatter3d(x=first[0], y=first[1], z=first[2], mode="lines",
                               name="mode shape (scaled)", line={"color": "navy", "width": 4}))
    phases = np.linspace(0.0, 2.0 * np.pi, ANIMATION_FRAMES, endpoint=False)
    frames = [edges_xyz(float(np.cos(phase))) for phase in phases]
    groups = {i: g for g in coincident_modes(modal) for i in g.indices}
    head = (f"mode {index + 1}: {modal.frequencies_hz[index]:.3f} Hz, "
            + ("coincides with mode " + "+".join(str(j + 1) for j in groups[index].indices
                                                 if j != index) if index in groups
               else f"{modal.labels[index]}, {modal.dominant_energy_percent[index]:.0f} % pure"))
    lo, hi = (body.cg - 0.8 * reach) * 1e3, (body.cg + 0.8 * reach) * 1e3
    fig = go.Figure(data=traces)
    fig.update_layout(
        title=head, height=520,
        scene={"xaxis": {"title": "X [mm]", "range": [lo[0], hi[0]]},
               "yaxis": {"title": "Y [mm]", "range": [lo[1], hi[1]]},
               "zaxis": {"title": "Z [mm]", "range": [lo[2], hi[2]]}, "aspectmode": "cube"},
    )
    return fig, {"trace": moving, "frames": frames}


_ANIMATION_JS = """
const mountoptAnimations = {};
function mountoptStep(id, k) {
  const a = mountoptAnimations[id];
  a.k = ((k % a.frames.length) + a.frames.length) % a.frames.length;
  const f = a.frames[a.k];
  return Plotly.restyle(id, {x: [f[0]], y: [f[1]], z: [f[2]]}, [a.trace]);
}
function mountoptToggle(id) {
  const a = mountoptAnimations[id];
  if (a.timer) { clearInterval(a.timer); a.timer = null; return false; }
  a.timer = setInterval(() => mountoptStep(id, a.k + 1), 80);
  return true;
}
"""


def _animated_div(fig_and_frames, div_id: str) -> str:
    import json

    fig, animation = fig_and_frames
    data = json.dumps({"trace": animation["trace"], "frames": animation["frames"], "k": 0,
                       "timer": None})
    return (f"<div>{_div(fig, div_id)}<button type=\"button\" id=\"{div_id}-play\" "
            f"onclick=\"this.textContent = mountoptToggle('{div_id}') ? 'pause' : 'play'\">"
            f"play</button><script>mountoptAnimations['{div_id}'] = {data};</script></div>")


_STYLE = """
body{font-family:sans-serif;margin:1.5em;max-width:1200px}
table{border-collapse:collapse;margin:0.5em 0 1.2em;font-size:0.85em}
td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}
th{background:#eee}
.modes{display:grid;grid-template-columns:1fr 1fr;gap:8px}
"""


def _page(title: str, sections: list) -> str:
    from plotly.offline import get_plotlyjs

    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{_html.escape(title)}</title><style>{_STYLE}</style>"
            f"<script type=\"text/javascript\">{get_plotlyjs()}</script>"
            f"<script type=\"text/javascript\">{_ANIMATION_JS}</script></head><body>"
            f"<h1>{_html.escape(title)}</h1>" + "\n".join(sections) + "</body></html>\n")


def _analysis_sections(go, problem, analysis, settings, design, responses, prefix: str) -> list:
    from .engineer_outputs import RESPONSE_HZ, analysis_tables

    sections = [_div(_mode_map(go, analysis, settings, design), f"{prefix}mode-map")]
    sections.append(_div(_frf(go, RESPONSE_HZ, {k: r["grounded"] for k, r in responses.items()},
                              "Grounded powerplant under a 1 N·m crank torque (eqs. 16, 25)"),
                         f"{prefix}frf"))
    sections.append(_div(_transmitted(go, RESPONSE_HZ, responses,
                                      [m.name for m in analysis.vehicle.mounts]),
                         f"{prefix}transmitted"))
    sections.append("<h2>Mode shapes of the grounded powerplant (press play)</h2>"
                    "<div class=\"modes\">" + "".join(
                        _animated_div(_mode_animation(go, analysis, i), f"{prefix}mode-{i + 1}")
                        for i in range(analysis.grounded.frequencies_hz.size)) + "</div>")
    sections.append("<h2>Tables</h2>" + "".join(_table_html(t) for _, t in
                                               analysis_tables(analysis)))
    return sections


def analysis_html(problem, analysis) -> str:
    """The HTML report of ``mountopt analyze --html`` (one self-contained page)."""
    from .engineer_outputs import _design_or_none, idle_responses
    from .settings import read_report_settings

    go = require_plotly()
    settings = read_report_settings(problem)
    responses = {"analysis": idle_responses(analysis.vehicle)}
    sections = _analysis_sections(go, problem, analysis, settings, _design_or_none(problem),
                                  responses, "")
    return _page(f"mountopt analysis — {analysis.vehicle.name}", sections)


def solve_html(problem, design, result, document: dict) -> str:
    """The HTML report of ``mountopt solve --html``: the optimum, with the baseline's curves."""
    from .engineer_outputs import idle_responses, solve_tables
    from .settings import read_report_settings

    go = require_plotly()
    settings = read_report_settings(problem)
    best = result.verification.analysis
    responses = {"baseline": idle_responses(result.baseline.analysis.vehicle),
                 "optimum": idle_responses(best.vehicle)}
    head = [f"<p><b>Status: {_html.escape(result.status)}</b> — "
            f"{_html.escape(result.message)}</p>"]
    head += [_table_html(t) for _, t in solve_tables(design, result, document)[:3]]
    sections = head + _analysis_sections(go, problem, best, settings, design, responses, "")
    return _page(f"mountopt solve — {design.name}", sections)
