"""Long streams thinned for a figure: a flight of any length is drawn from a bounded number of points."""

from __future__ import annotations

MAX_POINTS = 1000  # per vehicle, so at most 2000 kept: each panel is 600 pixels across


class Thinned:
    """Every k-th point of a stream, k doubling whenever more than twice `limit` are kept: evenly
    spaced, at most 2 × limit points, however long the stream."""

    def __init__(self, limit: int = MAX_POINTS) -> None:
        self._kept: list[tuple[float, ...]] = []
        self._limit, self._stride, self._seen = limit, 1, 0
        self._last: tuple[float, ...] | None = None

    def add(self, point: tuple[float, ...]) -> None:
        if self._seen % self._stride == 0:
            self._kept.append(point)
            if len(self._kept) > 2 * self._limit:
                del self._kept[1::2]  # the kept ones are the multiples of the doubled stride
                self._stride *= 2
        self._seen += 1
        self._last = point

    @property
    def points(self) -> list[tuple[float, ...]]:
        """The kept points, and the stream's last one: a figure shows where the flight ended."""
        if self._last is None or (self._kept and self._kept[-1] is self._last):
            return list(self._kept)
        return [*self._kept, self._last]
