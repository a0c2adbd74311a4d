"""Hypothesis strategies for small P1 instances (shared by the solver tests)."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st


def small_swarms(min_size: int = 2, max_size: int = 5, box: tuple[float, float, float] = (500.0, 500.0, 60.0)):
    """Swarms of ``min_size``..``max_size`` UAVs with coordinates on a 1 m grid in ``box``.

    Integer coordinates keep examples readable and avoid pathological near-ties of distances.
    """
    point = st.tuples(*(st.integers(0, int(side)) for side in box))
    return st.lists(point, min_size=min_size, max_size=max_size, unique=True).map(
        lambda rows: np.array(rows, dtype=float)
    )
