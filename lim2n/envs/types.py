"""Array type aliases shared by the env modules."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
"""A float64 numpy array."""
Array = npt.NDArray[Any]
"""A numpy array of any dtype."""
