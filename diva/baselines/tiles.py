"""Tile coding (Sutton & Barto 2018, §9.5.4), with hashing into a fixed table.

`n_tilings` grids of `tiles` x `tiles` x ... cells cover the box [low, high]; tiling k is
offset by ``k * (1, 3, 5, ...) / n_tilings`` of a tile width (the book's asymmetric
offsets), and each grid has one extra cell per dimension so that the offset grids still
cover the box. A point activates one tile per tiling; its features are the active tiles'
indices. Indices are hashed into `size` slots (Sutton's `IHT`: collision-free while the
table has room; when full, further tiles share slots by Python hashing).
"""

import numpy as np

from diva.errors import InvalidInputError


class TileCoder:
    """Active tile indices of points in a box.

    Args:
      low, high: bounds of the box (per dimension); points outside are clipped to it.
      n_tilings: number of offset tilings (the book: 8).
      tiles: cells per dimension of each tiling (the book: 8 over the range).
      size: size of the index table (features are in [0, size)).
      cache: remember each (cells, extra)'s indices (one dict look-up per point instead of
        one per tiling); False: always hash tiling by tiling, the reference the cache is
        tested against.
    """

    def __init__(self, low, high, n_tilings: int = 8, tiles: int = 8, size: int = 4096,
                 cache: bool = True):
        self.low = np.asarray(low, dtype=float)
        self.high = np.asarray(high, dtype=float)
        if self.low.shape != self.high.shape or self.low.ndim != 1 or \
                not np.all(self.high > self.low):
            raise InvalidInputError(f"need 1-D bounds with high > low, got {low!r}, {high!r}")
        if n_tilings < 1 or tiles < 1 or size < 1:
            raise InvalidInputError("n_tilings, tiles and size must be >= 1")
        self.n_tilings, self.tiles, self.size = int(n_tilings), int(tiles), int(size)
        dims = len(self.low)
        odd = 2 * np.arange(dims) + 1  # 1, 3, 5, ...
        self._offsets = (np.arange(self.n_tilings)[:, None] * odd[None, :]) \
            % self.n_tilings / self.n_tilings  # in tile widths
        self._scale = self.tiles / (self.high - self.low)
        self._table: dict[tuple, int] = {}
        self.collisions = 0
        # (cells bytes, extra) -> indices. Valid forever once computed: the table only
        # grows, and a full table's shared slot is a fixed hash of the key.
        self._cache: dict[tuple, np.ndarray] | None = {} if cache else None

    def cells(self, point) -> np.ndarray:
        """``(n_tilings, d)`` integer grid coordinates of the active tile of each tiling."""
        # minimum(maximum()) is np.clip's result without its Python-level dispatch.
        x = np.minimum(np.maximum(np.asarray(point, dtype=float), self.low), self.high)
        return np.floor((x - self.low) * self._scale + self._offsets).astype(int)

    def indices(self, point, extra: int = 0, cells: np.ndarray | None = None) -> np.ndarray:
        """The `n_tilings` active feature indices of `point`; `extra` (e.g. the action)
        selects a separate set of tiles; `cells` (from `cells(point)`) saves computing
        them again for the same point. The result must not be modified."""
        if cells is None:
            cells = self.cells(point)
        if self._cache is None:
            return self._hashed(cells, extra)
        key = (cells.tobytes(), extra)
        out = self._cache.get(key)
        if out is None:
            out = self._cache[key] = self._hashed(cells, extra)
        return out

    def _hashed(self, cells: np.ndarray, extra: int) -> np.ndarray:
        out = np.empty(self.n_tilings, dtype=int)
        for k, cell in enumerate(cells.tolist()):
            key = (k, extra, *cell)
            index = self._table.get(key)
            if index is None:
                if len(self._table) < self.size:
                    index = self._table[key] = len(self._table)
                else:  # table full: share a slot, as Sutton's IHT does
                    self.collisions += 1
                    index = hash(key) % self.size
            out[k] = index
        return out
