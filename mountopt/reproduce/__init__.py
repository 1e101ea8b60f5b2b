"""Reproduction of Courteille et al. (2005): ``mountopt reproduce`` and ``results/paper/``.

* :mod:`.paper_data` — the published numbers (Tables 3–4, section 3–4 claims);
* :mod:`.tables`, :mod:`.claims`, :mod:`.section43` — mountopt's numbers beside them;
* :mod:`.figures`, :mod:`.document` — Figures 4–9 on the paper's axes and ``REPRODUCTION.md``;
* :func:`reproduce` — the whole folder, written atomically.
"""

from .run import Reproduction, compute_reproduction, reproduce

__all__ = ["Reproduction", "compute_reproduction", "reproduce"]
