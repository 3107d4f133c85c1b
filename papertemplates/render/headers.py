"""The header line of each sheet: model name, scale, finished size, "sheet k of n"."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..fabricate.model import Fabrication
from ..mesh import Mesh

SEP = " \u00b7 "   # middle dot: in every standard PDF font's encoding


def model_size_text(fab: Fabrication) -> str:
    """'about 60 x 60 x 60 mm' from ``fab.size_mm`` (x, y, z extents), or ''."""
    size = fab.size_mm
    if size is None:
        return ""
    return "about " + " x ".join(f"{float(v):.0f}" for v in size) + " mm"


def scale_text(fab: Fabrication) -> str:
    return f"scale {fab.scale:.4g} mm per model unit"


def sheet_header(fab: Fabrication, k: int) -> str:
    """Header of sheet `k` (0-based) of `fab`."""
    parts = [fab.model_name, scale_text(fab)]
    size = model_size_text(fab)
    if size:
        parts.append(size)
    parts.append(f"sheet {k + 1} of {len(fab.sheets)}")
    return SEP.join(parts)


def with_model_size(fab: Fabrication, mesh_mm: Mesh | None) -> Fabrication:
    """`fab` with ``size_mm`` (x, y, z extents of `mesh_mm`) filled in when missing."""
    if mesh_mm is None or fab.size_mm is not None:
        return fab
    size = np.ptp(np.asarray(mesh_mm.vertices, dtype=np.float64), axis=0)
    return replace(fab, size_mm=(float(size[0]), float(size[1]), float(size[2])))
