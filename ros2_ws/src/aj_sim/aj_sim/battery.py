"""Battery model (paper Sections IV.B and V.G): drain in flight, refill in the recharge zone.

Outside the recharge zone the level falls at drain_rate [%/s]; inside it (centre within the
zone's radius of the recharge point) it rises at recharge_rate [%/s] (no drain there), up to
100 %. The level never goes below the lower bound (10 %): it is held there once depleted. The
depletion *event* fires on the substep where the level first reaches the bound; it fires again
only after the battery was recharged above the bound. With the model off the level is 100 %.
"""

import math


class Battery:
    """Battery level and depletion events; `update` runs once per physics substep."""

    def __init__(self, config, recharge_position, recharge_radius):
        self.enabled = config.battery
        self._initial = config.battery_initial
        self._drain = config.drain_rate
        self._recharge = config.recharge_rate
        self.lower_bound = config.battery_lower_bound
        self._px, self._py = recharge_position
        self._r2 = recharge_radius * recharge_radius
        self.level = 100.0
        self._armed = True
        self.reset()

    def reset(self) -> None:
        """Start of an episode: full (battery_initial) and armed."""
        self.level = self._initial if self.enabled else 100.0
        self._armed = True

    def in_zone(self, x: float, y: float) -> bool:
        """True when the centre (x, y) is inside the recharge zone."""
        dx, dy = x - self._px, y - self._py
        return dx * dx + dy * dy <= self._r2

    @property
    def at_lower_bound(self) -> bool:
        """The level is held at the lower bound (depleted)."""
        return self.enabled and self.level <= self.lower_bound

    def zone_margin(self, x: float, y: float) -> float:
        """Distance from (x, y) to the edge of the recharge zone [m], less a rounding margin:
        a centre that moves less than this stays on its side of the edge (`in_zone` keeps its
        value). 0 or less near the edge."""
        dx, dy = x - self._px, y - self._py
        return abs(math.sqrt(dx * dx + dy * dy) - math.sqrt(self._r2)) - 1e-9

    def update_substeps(self, dt: float, inside: bool, count: int) -> tuple:
        """`count` calls of `update(dt, inside)` in a row, without the call overhead (the same
        arithmetic in the same order). Returns (a depletion event happened, the level was at
        the lower bound after at least one of them)."""
        if not self.enabled or count <= 0:
            return False, False
        level, armed, lower = self.level, self._armed, self.lower_bound
        drain, recharge = self._drain * dt, self._recharge * dt
        if not inside and level - count * drain > lower + 1e-6:
            # Draining, far above the bound for all `count` updates: only the subtraction
            # matters (each update re-arms; the margin dwarfs the rounding of the sum).
            for _ in range(count):
                level -= drain
            self.level, self._armed = level, True
            return False, False
        if inside and level == 100.0 and level > lower + 1e-12:
            # Full in the zone: min(100, 100 + recharge) is 100 every time.
            self._armed = True
            return False, False
        event = low = False
        for _ in range(count):
            if inside:
                level = min(100.0, level + recharge)
            else:
                level -= drain
            if level <= lower + 1e-12:
                level = lower
                if armed:
                    armed = False
                    event = True
            elif level > lower:
                armed = True
            if level <= lower:
                low = True
        self.level, self._armed = level, armed
        return event, low

    def update(self, dt: float, inside: bool) -> bool:
        """Advance dt seconds, inside or outside the zone; True on a new depletion event."""
        if not self.enabled:
            return False
        if inside:
            self.level = min(100.0, self.level + self._recharge * dt)
        else:
            self.level -= self._drain * dt
        if self.level <= self.lower_bound + 1e-12:
            self.level = self.lower_bound
            if self._armed:
                self._armed = False
                return True
        elif self.level > self.lower_bound:
            self._armed = True
        return False
