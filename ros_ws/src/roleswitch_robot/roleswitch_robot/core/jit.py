"""numba settings for the core: compiled with an on-disk cache (NUMBA_CACHE_DIR)."""
from __future__ import annotations

import numba

# fastmath is off on purpose: it would let the compiler reorder float sums and break
# bit-for-bit reproducibility across machines and batch sizes.
njit = numba.njit(cache=True, nogil=True)
