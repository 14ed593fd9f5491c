"""The UAV's four range sensors (paper Section IV.B, Figure 8).

One beam along each axis from the body centre: up (+y), right (+x), down (-y), left (-x). A
range is the distance from the body surface (the centre distance minus the body half-width) to
the nearest wall or map border along the beam, computed exactly (axis-aligned ray against
axis-aligned rectangles) and capped at max_range. A beam that grazes a wall edge counts it.
"""


class RangeSensor:
    """Exact axis-aligned ranges to the walls of one world."""

    def __init__(self, world, body_radius: float, max_range: float):
        self._walls = world.walls
        self._width, self._height = world.size
        self._r = body_radius
        self._max = max_range

    def ranges(self, x: float, y: float) -> tuple:
        """(up, right, down, left) [m] from the body surface at centre (x, y), <= max_range."""
        up = self._height - y
        right = self._width - x
        down = y
        left = x
        for x0, y0, x1, y1 in self._walls:
            if x0 <= x <= x1:
                if y0 >= y:
                    up = min(up, y0 - y)
                elif y1 <= y:
                    down = min(down, y - y1)
                else:
                    up = down = 0.0
            if y0 <= y <= y1:
                if x0 >= x:
                    right = min(right, x0 - x)
                elif x1 <= x:
                    left = min(left, x - x1)
                else:
                    right = left = 0.0
        r, cap = self._r, self._max
        return (min(max(up - r, 0.0), cap), min(max(right - r, 0.0), cap),
                min(max(down - r, 0.0), cap), min(max(left - r, 0.0), cap))
