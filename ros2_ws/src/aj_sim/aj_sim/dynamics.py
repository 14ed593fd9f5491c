"""Point-mass UAV dynamics with swept collisions and bounces (paper Section IV.A).

A point mass m pushed by a force f along the commanded direction for the whole command
interval: acceleration a = f / m minus k v (linear air drag k = `drag`). The speed is clamped at
v_max after the drag; with drag it tends to f / (m k): the clamp acts only if that is > v_max.

Collision model. The footprint is an axis-aligned square of half-width `body_radius`; every wall
(and the border) is inflated by that half-width, so the footprint overlaps a wall iff its
centre is inside the inflated rectangle. The centre's path is tested swept against the open
inflated rectangles: the UAV never passes through a wall, whatever its speed and step size
(touching a face is allowed).

At a contact the normal velocity component v_n (towards the wall) decides:
- bounce (v_n > contact_speed): the normal component is reversed and scaled by `restitution`,
  the tangential component is kept; the impact speed recorded is |v| at contact (the full
  speed, not only its normal part), beside it the normal speed v_n and the side of the UAV
  the wall is on (UP..LEFT; on a corner, the axis with the larger v_n, x on a tie:
  `impact_normals`, `impact_walls`); the remaining time of the substep continues from the
  contact point, possibly hitting another wall (at most MAX_CONTACTS contacts per substep);
- resting contact (v_n <= contact_speed): the normal component is set to zero and, while the
  thrust pushes into the wall, the UAV slides along the face (no bounce, no impact). Without
  this, a UAV thrusting into a wall would bounce infinitely often in finite time (Zeno).

Integrators (`SimConfig.integrator`):
- 'substep' at physics_rate: within a substep the acceleration is constant (with drag, taken at
  the substep's start: a - k v), v_new = clamp(v + a dt), x += 0.5 (v + v_new) dt; the swept
  test uses that straight segment.
- 'exact': event-driven within each substep: exact ballistic motion, exact time of reaching
  v_max, then the exact speed-clamped motion (the velocity turns towards the thrust at constant
  speed; closed form below), exact wall-contact times. Needs drag = 0.

Broad phase: an interval keeps only the walls whose inflated box meets the box the UAV can
reach in it (v_max * T_i around it); a "free box" around the UAV that meets no inflated wall
lets a substep skip every wall test while the UAV stays inside it. Plain floats, no numpy.

The substep integrator also runs in C (dynamics_kernel.c, loaded by native.py), the same
operations in the same order (bit-identical trajectories); the Python methods below are the
reference, AJ_NATIVE=0 runs them (speeds: docs/benchmarks.md).
"""

import ctypes
import math

from . import native
from aj_vocab.directions import DIRECTIONS, DOWN, LEFT, RIGHT, UP, VECTORS

#: Contacts handled within one substep before the UAV is stopped for the rest of it [-].
MAX_CONTACTS = 32
_TOL = 1e-9
_INF = math.inf


class Dynamics:
    """State (x, y, vx, vy) of the UAV centre and its motion through the walls of a world."""

    def __init__(self, world, config, use_native: bool = True):
        """use_native=False runs the Python integrator even where the C kernel is built."""
        self.config = config
        self._rects = world.inflated_walls(config.body_radius)
        self._acc = config.acceleration
        self._v_max = config.v_max
        self._restitution = config.restitution
        self._contact_speed = config.contact_speed
        self._drag = config.drag
        self._dt = config.dt
        self._n = config.substeps_per_interval
        self._exact = config.integrator == 'exact'
        self.x = self.y = self.vx = self.vy = 0.0
        self._ax = self._ay = 0.0
        self.clear_impacts()
        self.resting_contacts = 0
        self.stalls = 0
        self._cand = self._rects
        self._reach = (-_INF, -_INF, _INF, _INF)
        self._box = (0.0, 0.0, 0.0, 0.0)
        self._box_here = False
        self._lib = native.kernel() if use_native and not self._exact else None
        if self._lib is not None:
            self._init_native()

    def _init_native(self):
        d = self._d = native.Dyn()
        self._dref = ctypes.pointer(d)
        c = self.config
        d.v_max, d.restitution, d.contact_speed = c.v_max, c.restitution, c.contact_speed
        d.drag, d.dt, d.substeps_per_interval = c.drag, c.dt, self._n
        flat = [v for rect in self._rects for v in rect]
        self._c_rects = (ctypes.c_double * max(len(flat), 1))(*flat)
        self._c_cand = (ctypes.c_double * max(len(flat), 1))()
        d.rects = ctypes.cast(self._c_rects, ctypes.POINTER(ctypes.c_double))
        d.cand = ctypes.cast(self._c_cand, ctypes.POINTER(ctypes.c_double))
        d.nrects = len(self._rects)
        self._c_goal = None
        self._c_capacity = 0
        self._reserve_impacts(self._n)
        self._c_begin = self._lib.aj_begin_interval
        self._c_advance = self._lib.aj_advance

    def _reserve_impacts(self, n):
        capacity = max(n, 1) * MAX_CONTACTS
        if capacity > self._c_capacity:  # three doubles per impact: speed, normal, wall
            self._c_impacts = (ctypes.c_double * (3 * capacity))()
            self._d.impacts = ctypes.cast(self._c_impacts, ctypes.POINTER(ctypes.c_double))
            self._d.max_impacts = self._c_capacity = capacity

    @property
    def native(self) -> bool:
        """Whether the C kernel integrates (substep integrator, kernel built)."""
        return self._lib is not None

    def clear_impacts(self) -> None:
        """Forget the impacts recorded so far: `impacts` (|v| at each bounce), `impact_normals`
        (the normal speed v_n of each) and `impact_walls` (the side of the UAV the wall was on,
        UP..LEFT), three lists of one length."""
        self.impacts = []
        self.impact_normals = []
        self.impact_walls = []

    # State -------------------------------------------------------------------------------------
    def reset(self, x: float, y: float, vx: float = 0.0, vy: float = 0.0) -> None:
        """Place the UAV (no thrust until `begin_interval`)."""
        self.x, self.y, self.vx, self.vy = float(x), float(y), float(vx), float(vy)
        self._ax = self._ay = 0.0
        self.clear_impacts()
        self.begin_interval(None)

    def set_thrust(self, direction) -> None:
        """Thrust along `direction` (0..3) from now on, or none for None."""
        if direction is None:
            self._ax = self._ay = 0.0
            return
        if direction not in DIRECTIONS:
            raise ValueError('direction must be one of 0..3 (UP, RIGHT, DOWN, LEFT), '
                             f'got {direction!r}')
        ux, uy = VECTORS[direction]
        self._ax, self._ay = ux * self._acc, uy * self._acc

    def begin_interval(self, direction) -> None:
        """Start a command interval: set the thrust, clear the impact list, pick the walls the
        UAV can reach within one interval (broad phase)."""
        self.set_thrust(direction)
        self.clear_impacts()
        if self._lib is not None:
            d = self._d
            d.x, d.y = self.x, self.y
            self._c_begin(self._dref)
            self._box_here = True
            return
        reach = self._v_max * self._n * self._dt * (1.0 + 1e-6) + 1e-6
        x, y = self.x, self.y
        bx0, by0, bx1, by1 = x - reach, y - reach, x + reach, y + reach
        self._reach = (bx0, by0, bx1, by1)
        self._cand = tuple(w for w in self._rects
                           if w[0] < bx1 and bx0 < w[2] and w[1] < by1 and by0 < w[3])
        self._box = self._free_box(x, y)
        self._box_here = True

    # Broad phase -------------------------------------------------------------------------------
    def _free_box(self, x, y):
        """An axis-aligned box containing (x, y), inside the reach box, meeting no inflated wall.

        Each candidate wall that meets the box is cut off along the axis on which it is further
        from (x, y). The box is closed and may have (x, y) on its boundary (resting contact).
        """
        bx0, by0, bx1, by1 = self._reach
        for x0, y0, x1, y1 in self._cand:
            if x1 <= bx0 or x0 >= bx1 or y1 <= by0 or y0 >= by1:
                continue
            sx, sy = _gap(x, x0, x1), _gap(y, y0, y1)
            if sx < 0.0 and sy < 0.0:
                return (x, y, x, y)  # inside a wall (never in a valid state): no free box
            if sx >= sy:
                if x <= x0:
                    bx1 = x0
                else:
                    bx0 = x1
            elif y <= y0:
                by1 = y0
            else:
                by0 = y1
        return (bx0, by0, bx1, by1)

    # Integration -------------------------------------------------------------------------------
    def advance(self, n: int, goal) -> tuple:
        """Integrate up to n substeps; stop after the substep that ends with the centre inside
        the closed goal rectangle `goal` (x0, y0, x1, y1). Returns (substeps done, reached)."""
        if self._exact:
            return self._advance_exact(n, goal)
        if self._lib is not None:
            return self._advance_native(n, goal)
        return self._advance_substep(n, goal)

    def _advance_native(self, n, goal):
        # dynamics_kernel.c's aj_advance: _advance_substep in C. The Python attributes stay the
        # state; the kernel's struct holds the interval's broad phase and free box.
        d = self._d
        if goal is not self._c_goal:
            d.goal[:] = goal
            self._c_goal = goal
        if n * MAX_CONTACTS > self._c_capacity:
            self._reserve_impacts(n)
        d.x, d.y, d.vx, d.vy, d.ax, d.ay = self.x, self.y, self.vx, self.vy, self._ax, self._ay
        d.box_here = self._box_here
        done = self._c_advance(self._dref, n)
        if done < 0:
            raise RuntimeError('dynamics kernel: impact buffer overflow')
        self.x, self.y, self.vx, self.vy = d.x, d.y, d.vx, d.vy
        self._box_here = bool(d.box_here)
        if d.nimpacts:
            buffer = self._c_impacts[:3 * d.nimpacts]
            self.impacts.extend(buffer[0::3])
            self.impact_normals.extend(buffer[1::3])
            self.impact_walls.extend(int(w) for w in buffer[2::3])
        if d.resting:
            self.resting_contacts += d.resting
        if d.stalls:
            self.stalls += d.stalls
        return done, bool(d.reached)

    def _advance_substep(self, n, goal):
        # The hot loop (100 substeps per command interval): plain floats in locals. Two tests are
        # skipped when their outcome is known, which changes no result: the goal test while the
        # goal lies outside the interval's reach box (the centre cannot leave that box, the
        # broad phase relies on the same bound), and the recomputation of the free box when it
        # was computed at the current position already (it is a function of the position).
        x, y, vx, vy = self.x, self.y, self.vx, self.vy
        ax, ay = self._ax, self._ay
        dt = self._dt
        half_dt = 0.5 * dt
        dvx, dvy = ax * dt, ay * dt  # the velocity change of a substep without drag
        v_max = self._v_max
        v_max2 = v_max * v_max
        drag = self._drag
        sqrt = math.sqrt
        bx0, by0, bx1, by1 = self._box
        box_here = self._box_here  # the free box was computed at (x, y)
        gx0, gy0, gx1, gy1 = goal
        rx0, ry0, rx1, ry1 = self._reach
        goal_near = gx0 <= rx1 and rx0 <= gx1 and gy0 <= ry1 and ry0 <= gy1
        done = 0
        reached = False
        while done < n:
            if drag:
                ex, ey = ax - drag * vx, ay - drag * vy
                dvx, dvy = ex * dt, ey * dt
            nvx = vx + dvx
            nvy = vy + dvy
            s2 = nvx * nvx + nvy * nvy
            if s2 > v_max2:
                f = v_max / sqrt(s2)
                nvx *= f
                nvy *= f
            nx = x + (vx + nvx) * half_dt
            ny = y + (vy + nvy) * half_dt
            if bx0 <= nx <= bx1 and by0 <= ny <= by1:
                box_here = False
            else:
                if not box_here:
                    bx0, by0, bx1, by1 = self._free_box(x, y)
                if bx0 <= nx <= bx1 and by0 <= ny <= by1:
                    box_here = False
                else:
                    nx, ny, nvx, nvy = self._swept_substep(x, y, vx, vy, ex if drag else ax,
                                                           ey if drag else ay, dt)
                    bx0, by0, bx1, by1 = self._free_box(nx, ny)
                    box_here = True
            x, y, vx, vy = nx, ny, nvx, nvy
            done += 1
            if goal_near and gx0 <= x <= gx1 and gy0 <= y <= gy1:
                reached = True
                break
        self.x, self.y, self.vx, self.vy = x, y, vx, vy
        self._box = (bx0, by0, bx1, by1)
        self._box_here = box_here
        return done, reached

    def _swept_substep(self, x, y, vx, vy, ax, ay, dt):
        """One substep with wall tests: straight segment at the mean velocity, contacts handled
        in order over the remaining time. Returns the new (x, y, vx, vy)."""
        v_max = self._v_max
        v_max2 = v_max * v_max
        remaining = dt
        for _ in range(MAX_CONTACTS):
            nvx = vx + ax * remaining
            nvy = vy + ay * remaining
            s2 = nvx * nvx + nvy * nvy
            if s2 > v_max2:
                f = v_max / math.sqrt(s2)
                nvx *= f
                nvy *= f
            dx = 0.5 * (vx + nvx) * remaining
            dy = 0.5 * (vy + nvy) * remaining
            hit = self._segment_hit(x, y, dx, dy)
            if hit is None:
                return x + dx, y + dy, nvx, nvy
            s, rect, axis_x, axis_y = hit
            x += s * dx
            y += s * dy
            cvx = vx + s * (nvx - vx)
            cvy = vy + s * (nvy - vy)
            # Snap onto the face entered so that rounding never leaves the centre inside.
            if axis_x:
                x = rect[0] if dx > 0.0 else rect[2]
            if axis_y:
                y = rect[1] if dy > 0.0 else rect[3]
            sgn_x = 1.0 if dx > 0.0 else -1.0
            sgn_y = 1.0 if dy > 0.0 else -1.0
            cvx, cvy, push_x, push_y = self._contact(cvx, cvy, axis_x, axis_y, sgn_x, sgn_y,
                                                     ax, ay)
            if push_x:
                ax = 0.0
            if push_y:
                ay = 0.0
            vx, vy = cvx, cvy
            remaining *= 1.0 - s
            if remaining <= 0.0:
                return x, y, vx, vy
        self.stalls += 1
        return x, y, 0.0, 0.0

    def _segment_hit(self, x, y, dx, dy):
        """Earliest entry of the segment (x, y) + s (dx, dy), s in [0, 1], into an open candidate
        rectangle: (s, rect, normal is x, normal is y), or None."""
        ex, ey = x + dx, y + dy
        best = _INF
        result = None
        for rect in self._cand:
            x0, y0, x1, y1 = rect
            if dx >= 0.0:
                if ex <= x0 or x >= x1:
                    continue
            elif x <= x0 or ex >= x1:
                continue
            if dy >= 0.0:
                if ey <= y0 or y >= y1:
                    continue
            elif y <= y0 or ey >= y1:
                continue
            tx0, tx1 = _slab(x, dx, x0, x1)
            ty0, ty1 = _slab(y, dy, y0, y1)
            te = tx0 if tx0 > ty0 else ty0
            tl = tx1 if tx1 < ty1 else ty1
            if te < tl and te < best:
                best = te
                result = (rect, tx0 >= ty0, ty0 >= tx0)
        if result is None:
            return None
        return (best if best > 0.0 else 0.0,) + result

    def _contact(self, vx, vy, axis_x, axis_y, sgn_x, sgn_y, ax, ay):
        """Resolve a contact on the given normal axes (sgn: direction into the wall).

        Returns the new velocity and, per axis, whether the thrust pushes into a resting face
        (then the caller drops that thrust component while sliding)."""
        app_x = vx * sgn_x if axis_x else 0.0
        app_y = vy * sgn_y if axis_y else 0.0
        if app_x > self._contact_speed or app_y > self._contact_speed:
            self.impacts.append(math.sqrt(vx * vx + vy * vy))
            if app_x >= app_y:
                self.impact_normals.append(app_x)
                self.impact_walls.append(RIGHT if sgn_x > 0.0 else LEFT)
            else:
                self.impact_normals.append(app_y)
                self.impact_walls.append(UP if sgn_y > 0.0 else DOWN)
            e = self._restitution
            if axis_x:
                vx = -e * vx if app_x > 0.0 else vx
            if axis_y:
                vy = -e * vy if app_y > 0.0 else vy
            return vx, vy, False, False
        self.resting_contacts += 1
        push_x = push_y = False
        if axis_x:
            vx = 0.0
            push_x = ax * sgn_x > 0.0
        if axis_y:
            vy = 0.0
            push_y = ay * sgn_y > 0.0
        return vx, vy, push_x, push_y

    # Exact integrator --------------------------------------------------------------------------
    def _advance_exact(self, n, goal):
        gx0, gy0, gx1, gy1 = goal
        done = 0
        reached = False
        while done < n:
            self._exact_substep(self._dt)
            done += 1
            if gx0 <= self.x <= gx1 and gy0 <= self.y <= gy1:
                reached = True
                break
        return done, reached

    def _exact_substep(self, tau):
        """Integrate exactly over tau seconds: events are reaching v_max, wall contacts and
        sliding off the end of a face."""
        x, y, vx, vy = self.x, self.y, self.vx, self.vy
        reach = self._v_max * tau + 1e-9
        bx0, by0, bx1, by1 = self._free_box(x, y)
        tests = not (bx0 <= x - reach and x + reach <= bx1
                     and by0 <= y - reach and y + reach <= by1)
        ax, ay = self._ax, self._ay
        resting = None  # (rect, axis, sign into the wall) while sliding on a face
        left = tau
        for _ in range(4 * MAX_CONTACTS):
            if left <= 0.0:
                break
            eax, eay = ax, ay
            if resting is not None:
                rect, axis, sgn = resting
                if axis == 0:
                    eax = 0.0
                else:
                    eay = 0.0
            seg = _segment(x, y, vx, vy, eax, eay, self._v_max)
            t_end = min(left, seg.t_end)
            event = 'end' if t_end == left else 'phase'
            if resting is not None:
                # Sliding: tangential motion is uniform (thrust is normal to the face).
                rect, axis, sgn = resting
                q, v = (y, vy) if axis == 0 else (x, vx)
                lo, hi = (rect[1], rect[3]) if axis == 0 else (rect[0], rect[2])
                t_off = _INF
                if v > 0.0:
                    t_off = (hi - q) / v
                elif v < 0.0:
                    t_off = (lo - q) / v
                if t_off <= t_end:
                    t_end, event = max(t_off, 0.0), 'off'
            hit = self._curve_hit(seg, t_end) if tests else None
            if hit is not None:
                t_h, rect, axis_x, axis_y, sgn_x, sgn_y = hit
                x, y = seg.pos(t_h)
                cvx, cvy = seg.vel(t_h)
                if axis_x:
                    x = rect[0] if sgn_x > 0.0 else rect[2]
                if axis_y:
                    y = rect[1] if sgn_y > 0.0 else rect[3]
                vx, vy, push_x, push_y = self._contact(cvx, cvy, axis_x, axis_y, sgn_x, sgn_y,
                                                       ax, ay)
                if push_x:
                    resting = (rect, 0, sgn_x)
                elif push_y:
                    resting = (rect, 1, sgn_y)
                left -= t_h
                continue
            x, y = seg.pos(t_end)
            vx, vy = seg.vel(t_end)
            left -= t_end
            if event == 'off':
                resting = None
            elif event == 'phase' and seg.kind == 'ballistic':
                s = math.hypot(vx, vy)  # reached v_max: make it exact
                if s > 0.0:
                    vx, vy = vx * self._v_max / s, vy * self._v_max / s
        if left > 0.0:
            self.stalls += 1
            vx = vy = 0.0
        self.x, self.y, self.vx, self.vy = x, y, vx, vy

    def _curve_hit(self, seg, t_end):
        """Earliest entry of the motion `seg` over [0, t_end] into an open candidate rectangle:
        (t, rect, normal is x, normal is y, sign into the wall along x, along y), or None."""
        px0, py0, px1, py1 = seg.bbox(t_end)
        best = _INF
        result = None
        for rect in self._cand:
            x0, y0, x1, y1 = rect
            if px1 < x0 or px0 > x1 or py1 < y0 or py0 > y1:
                continue
            for axis, lo, hi, olo, ohi in ((0, x0, x1, y0, y1), (1, y0, y1, x0, x1)):
                for face, inward in ((lo, 1.0), (hi, -1.0)):
                    for t in seg.roots(axis, face, min(t_end, best)):
                        d = seg.dvel(axis, t) * inward
                        if d < -_TOL or (abs(d) <= _TOL and seg.dacc(axis, t) * inward <= 0.0):
                            continue  # leaving or grazing the face
                        o = seg.dpos(1 - axis, t)
                        o_in = 1.0
                        if olo < o < ohi:
                            corner = False
                        elif abs(o - olo) <= _TOL or abs(o - ohi) <= _TOL:
                            o_in = 1.0 if abs(o - olo) <= _TOL else -1.0
                            if seg.dvel(1 - axis, t) * o_in <= _TOL:
                                continue  # passes the corner outside
                            corner = True
                        else:
                            continue
                        if t < best:
                            best = t
                            if axis == 0:
                                result = (rect, True, corner, inward, o_in)
                            else:
                                result = (rect, corner, True, o_in, inward)
                        break
        if result is None:
            return None
        return (best,) + result


def _gap(v, lo, hi):
    """Distance from v to the interval [lo, hi] of one axis; -1 strictly inside it."""
    if v <= lo:
        return lo - v
    if v >= hi:
        return v - hi
    return -1.0


def _slab(p, d, lo, hi):
    """(s0, s1): p + s d enters the slab lo..hi of one axis at s0 and leaves it at s1
    (-inf, inf when d is 0: the segment runs along the slab)."""
    if d > 0.0:
        return (lo - p) / d, (hi - p) / d
    if d < 0.0:
        return (hi - p) / d, (lo - p) / d
    return -_INF, _INF


def _segment(x, y, vx, vy, ax, ay, v_max):
    """The analytic motion under constant thrust until its next phase change."""
    a2 = ax * ax + ay * ay
    s2 = vx * vx + vy * vy
    at_limit = s2 >= v_max * v_max * (1.0 - 1e-12)
    dot = vx * ax + vy * ay
    if a2 == 0.0:
        return _Ballistic(x, y, vx, vy, 0.0, 0.0, _INF)
    if not at_limit or dot < 0.0:
        b = dot
        c0 = s2 - v_max * v_max
        disc = math.sqrt(max(b * b - a2 * c0, 0.0))
        if b > 0.0:
            t_clamp = -c0 / (b + disc) if b + disc > 0.0 else 0.0
        else:
            t_clamp = (disc - b) / a2
        return _Ballistic(x, y, vx, vy, ax, ay, max(t_clamp, 0.0))
    # At v_max with thrust not against the motion: turning at constant speed.
    a = math.sqrt(a2)
    cos0 = max(-1.0, min(1.0, dot / (math.sqrt(s2) * a)))
    theta0 = math.acos(cos0)
    if theta0 <= 1e-12:
        f = v_max / math.sqrt(s2)
        return _Ballistic(x, y, vx * f, vy * f, 0.0, 0.0, _INF)
    return _Turning(x, y, vx, vy, ax, ay, v_max, theta0)


class _Ballistic:
    """q(t) = q0 + v t + a t^2 / 2 per axis (a = 0: uniform motion)."""

    kind = 'ballistic'

    def __init__(self, x, y, vx, vy, ax, ay, t_end):
        self.p = (x, y)
        self.v = (vx, vy)
        self.a = (ax, ay)
        self.t_end = t_end

    def pos(self, t):
        return (self.p[0] + (self.v[0] + 0.5 * self.a[0] * t) * t,
                self.p[1] + (self.v[1] + 0.5 * self.a[1] * t) * t)

    def vel(self, t):
        return self.v[0] + self.a[0] * t, self.v[1] + self.a[1] * t

    def dpos(self, axis, t):
        return self.p[axis] + (self.v[axis] + 0.5 * self.a[axis] * t) * t

    def dvel(self, axis, t):
        return self.v[axis] + self.a[axis] * t

    def dacc(self, axis, t):
        return self.a[axis]

    def bbox(self, t_end):
        lo = [min(self.p[k], self.dpos(k, t_end)) for k in (0, 1)]
        hi = [max(self.p[k], self.dpos(k, t_end)) for k in (0, 1)]
        for k in (0, 1):
            if self.a[k] != 0.0:
                tv = -self.v[k] / self.a[k]
                if 0.0 < tv < t_end:
                    q = self.dpos(k, tv)
                    lo[k], hi[k] = min(lo[k], q), max(hi[k], q)
        return lo[0], lo[1], hi[0], hi[1]

    def roots(self, axis, face, t_max):
        """Times in [0, t_max] at which the coordinate equals `face`, ascending."""
        c = self.p[axis] - face
        b = self.v[axis]
        a = 0.5 * self.a[axis]
        if abs(c) <= _TOL:
            out = [0.0]
            if a != 0.0 and _TOL < -b / a <= t_max:
                out.append(-b / a)
            return out
        if a == 0.0:
            if b == 0.0:
                return []
            t = -c / b
            return [t] if 0.0 <= t <= t_max else []
        disc = b * b - 4.0 * a * c
        if disc < 0.0:
            return []
        sq = math.sqrt(disc)
        q = -0.5 * (b + sq) if b >= 0.0 else -0.5 * (b - sq)
        ts = sorted({q / a, c / q} if q != 0.0 else {-b / (2.0 * a)})
        return [t for t in ts if 0.0 <= t <= t_max]


class _Turning:
    """Motion at constant speed v_max while the thrust turns the velocity towards itself.

    With theta the angle between v and the thrust a (|a| = A), dtheta/dt = -(A / v_max) sin theta,
    so u = tan(theta / 2) = u0 exp(-c t), c = A / v_max. Displacements (along the thrust and
    across it, towards the side of the initial velocity):
        D_par(t)  = v_max t + (v_max / c) ln((1 + u^2) / (1 + u0^2)),
        D_perp(t) = (v_max / c) (theta0 - theta(t)).
    Both are monotone in t, so each face is crossed at most once; both invert in closed form.
    This is the continuous-time limit of the substep rule v_new = clamp(v + a dt).
    """

    kind = 'turning'

    def __init__(self, x, y, vx, vy, ax, ay, v_max, theta0):
        self.p = (x, y)
        self.t_end = _INF
        self.v_max = v_max
        a = math.hypot(ax, ay)
        self.c = a / v_max
        self.acc = a
        self.theta0 = theta0
        self.u0 = math.tan(0.5 * theta0)
        self.par = 0 if ax != 0.0 else 1             # thrust axis
        self.s_par = 1.0 if (ax + ay) > 0.0 else -1.0
        v_perp = vy if self.par == 0 else vx
        self.s_perp = 1.0 if v_perp >= 0.0 else -1.0

    def _theta(self, t):
        return 2.0 * math.atan(self.u0 * math.exp(-self.c * t))

    def _d_par(self, t):
        u = self.u0 * math.exp(-self.c * t)
        return self.v_max * t + (self.v_max / self.c) * math.log((1.0 + u * u)
                                                                  / (1.0 + self.u0 * self.u0))

    def _d_perp(self, t):
        return (self.v_max / self.c) * (self.theta0 - self._theta(t))

    def dpos(self, axis, t):
        if axis == self.par:
            return self.p[axis] + self.s_par * self._d_par(t)
        return self.p[axis] + self.s_perp * self._d_perp(t)

    def pos(self, t):
        return self.dpos(0, t), self.dpos(1, t)

    def dvel(self, axis, t):
        th = self._theta(t)
        if axis == self.par:
            return self.s_par * self.v_max * math.cos(th)
        return self.s_perp * self.v_max * math.sin(th)

    def vel(self, t):
        return self.dvel(0, t), self.dvel(1, t)

    def dacc(self, axis, t):
        th = self._theta(t)
        if axis == self.par:
            return self.s_par * self.acc * math.sin(th) ** 2
        return -self.s_perp * self.acc * math.sin(th) * math.cos(th)

    def bbox(self, t_end):
        ends = [self.pos(0.0), self.pos(t_end)]
        return (min(e[0] for e in ends), min(e[1] for e in ends),
                max(e[0] for e in ends), max(e[1] for e in ends))

    def roots(self, axis, face, t_max):
        if axis == self.par:
            d = self.s_par * (face - self.p[axis])
            if abs(d) <= _TOL:
                return [0.0]
            if d < 0.0:
                return []
            # 1 + u0^2 w^2 = K w with w = exp(-c t), K = (1 + u0^2) exp(c d / v_max)
            k = (1.0 + self.u0 * self.u0) * math.exp(self.c * d / self.v_max)
            disc = max(k * k - 4.0 * self.u0 * self.u0, 0.0)
            w = 2.0 / (k + math.sqrt(disc))
            t = -math.log(w) / self.c
        else:
            d = self.s_perp * (face - self.p[axis])
            if abs(d) <= _TOL:
                return [0.0]
            if d < 0.0:
                return []
            theta = self.theta0 - self.c * d / self.v_max
            if theta <= 0.0:
                return []
            t = math.log(self.u0 / math.tan(0.5 * theta)) / self.c
        return [t] if 0.0 <= t <= t_max else []
