"""The UAV's four range sensors (paper Section IV.B, Figure 8).

One beam along each axis from the body centre: up (+y), right (+x), down (-y), left (-x). A
range is the distance from the body surface (the centre distance minus the body half-width) to
the nearest wall or map border along the beam, computed exactly (axis-aligned ray against
axis-aligned rectangles) and capped at max_range. A beam that grazes a wall edge counts it.

`ranges32`, what the env reports, runs in C where the kernel is built (dynamics_kernel.c's
aj_ranges, the same operations as `ranges`, then the same float32 rounding as `f32`).
"""

import ctypes

from . import native
from aj_vocab.float32 import f32


class RangeSensor:
    """Exact axis-aligned ranges to the walls of one world."""

    def __init__(self, world, body_radius: float, max_range: float, use_native: bool = True):
        self._walls = world.walls
        self._width, self._height = world.size
        self._r = body_radius
        self._max = max_range
        lib = native.kernel() if use_native else None
        if lib is not None:
            flat = [v for wall in self._walls for v in wall]
            self._c_walls = (ctypes.c_double * max(len(flat), 1))(*flat)
            self._c_out = (ctypes.c_double * 4)()
            self._c_args = (self._c_walls, len(self._walls), float(self._width),
                            float(self._height), float(self._r), float(self._max))
            self._c_ranges = lib.aj_ranges
        else:
            self._c_ranges = None

    def ranges32(self, x: float, y: float) -> tuple:
        """`ranges` rounded to float32, as the env reports them."""
        if self._c_ranges is None:
            up, right, down, left = self.ranges(x, y)
            return (f32(up), f32(right), f32(down), f32(left))
        out = self._c_out
        self._c_ranges(*self._c_args, x, y, 1, out)
        return (out[0], out[1], out[2], out[3])

    def ranges(self, x: float, y: float) -> tuple:
        """(up, right, down, left) [m] from the body surface at centre (x, y), <= max_range."""
        up = self._height - y
        right = self._width - x
        down = y
        left = x
        for x0, y0, x1, y1 in self._walls:
            if x0 <= x <= x1:   # across the vertical beams
                up, down = _beams(y, y0, y1, up, down)
            if y0 <= y <= y1:   # across the horizontal beams
                right, left = _beams(x, x0, x1, right, left)
        r, cap = self._r, self._max
        return (min(max(up - r, 0.0), cap), min(max(right - r, 0.0), cap),
                min(max(down - r, 0.0), cap), min(max(left - r, 0.0), cap))


def _beams(v, lo, hi, ahead, behind):
    """The beams ahead (+) and behind (-) of v along one axis, given a wall that spans lo..hi
    along it and lies across the beams' line: the beam on the wall's side ends at the wall if
    that is nearer; both are 0 when v lies within lo..hi."""
    if lo >= v:
        return min(ahead, lo - v), behind
    if hi <= v:
        return ahead, min(behind, v - hi)
    return 0.0, 0.0
