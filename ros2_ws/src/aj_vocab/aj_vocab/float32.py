"""Rounding to float32, the precision of the message fields that carry ranges, battery,
impact speeds and rewards."""

import math
import struct

_FLOAT32 = struct.Struct('f')


def f32(x: float) -> float:
    """x rounded to the nearest float32: values that travel in float32 message fields (ranges,
    battery, impact speeds, reward) are reported rounded so a message round trip is lossless
    and the node graph sees exactly what the batch runner sees.

    Same value as float(numpy.float32(x)) (both are the C double -> float conversion, round to
    nearest even), without numpy's overhead on a scalar."""
    try:
        return _FLOAT32.unpack(_FLOAT32.pack(x))[0]
    except OverflowError:  # beyond the float32 range, where numpy gives +-inf
        return math.copysign(math.inf, x)
