"""The hierarchy's words shared by every package: primitive directions (same numbers as
aj_msgs/PrimitiveCommand), the extra options, and the names of the levels."""

UP, RIGHT, DOWN, LEFT = 0, 1, 2, 3
DIRECTIONS = (UP, RIGHT, DOWN, LEFT)
NAMES = ('UP', 'RIGHT', 'DOWN', 'LEFT')

#: Unit thrust vector (x, y) of each direction in the map frame (x right, y up).
VECTORS = ((0.0, 1.0), (1.0, 0.0), (0.0, -1.0), (-1.0, 0.0))

#: The strategist's extra option: the root chose to recharge and the fixed recharge policy flies.
RECHARGE = 4
#: No option active (flat and random actors).
NO_OPTION = 255

#: The hierarchy's levels, lowest first (node names, topic prefixes, judge levels).
LEVELS = ('tactician', 'strategist', 'root')


def opposite(direction: int) -> int:
    """Return the direction pointing the other way (UP <-> DOWN, RIGHT <-> LEFT)."""
    if direction not in DIRECTIONS:
        raise ValueError(f'direction must be one of 0..3 (UP, RIGHT, DOWN, LEFT), got {direction!r}')
    return (direction + 2) % 4


def name(direction: int) -> str:
    """Human-readable name of a direction or option."""
    if direction in DIRECTIONS:
        return NAMES[direction]
    if direction == RECHARGE:
        return 'RECHARGE'
    return f'<{direction}>'
