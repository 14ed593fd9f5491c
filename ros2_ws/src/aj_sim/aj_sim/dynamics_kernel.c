/* The substep integrator of aj_sim.dynamics in C: the same arithmetic, operation for
 * operation, as Dynamics._advance_substep and the methods it calls (begin_interval,
 * _free_box, _swept_substep, _segment_hit, _contact). The Python code is the reference; a test
 * runs both over thousands of intervals and compares every bit of every state.
 *
 * Bit-identical results need IEEE double arithmetic evaluated in source order: compile without
 * -ffast-math and with -ffp-contract=off (no fused multiply-add), as aj_sim/native.py does.
 * sqrt is correctly rounded in both C and Python.
 *
 * aj_ranges is sensors.RangeSensor.ranges in the same way.
 *
 * No Python API: aj_sim/native.py loads this with ctypes and mirrors struct aj_dyn.
 */
#include <math.h>

#define AJ_MAX_CONTACTS 32 /* dynamics.MAX_CONTACTS */
#define AJ_KERNEL_VERSION 3

typedef struct {
    /* State, read and written by the caller around each call. */
    double x, y, vx, vy, ax, ay;
    /* Configuration. */
    double v_max, restitution, contact_speed, drag, dt;
    /* Broad phase of the interval (begin_interval), free box, goal of the advance. */
    double reach[4], box[4], goal[4];
    int substeps_per_interval;
    int box_here;
    int nrects, ncand;
    /* Outputs of the last advance: impacts recorded, counter increments, goal reached. */
    int nimpacts, max_impacts, resting, stalls, reached;
    const double *rects; /* nrects x (x0, y0, x1, y1), inflated walls */
    double *cand;        /* ncand x 4, candidates of the interval, in rects order */
    double *impacts;     /* max_impacts x (speed, normal speed, wall UP..LEFT as a double) */
} aj_dyn;

int aj_kernel_version(void) { return AJ_KERNEL_VERSION; }

int aj_sizeof_dyn(void) { return (int)sizeof(aj_dyn); }

/* Distance from v to [lo, hi] on one axis, -1 strictly inside (dynamics._gap). */
static double gap(double v, double lo, double hi)
{
    if (v <= lo)
        return lo - v;
    if (v >= hi)
        return v - hi;
    return -1.0;
}

/* Where p + s d enters (*s0) and leaves (*s1) the slab lo..hi of one axis (dynamics._slab). */
static void slab(double p, double d, double lo, double hi, double *s0, double *s1)
{
    if (d > 0.0) {
        *s0 = (lo - p) / d;
        *s1 = (hi - p) / d;
    } else if (d < 0.0) {
        *s0 = (hi - p) / d;
        *s1 = (lo - p) / d;
    } else {
        *s0 = -INFINITY;
        *s1 = INFINITY;
    }
}

static void free_box(const aj_dyn *d, double x, double y, double *out)
{
    double bx0 = d->reach[0], by0 = d->reach[1], bx1 = d->reach[2], by1 = d->reach[3];
    for (int i = 0; i < d->ncand; i++) {
        const double *w = d->cand + 4 * i;
        double x0 = w[0], y0 = w[1], x1 = w[2], y1 = w[3], sx, sy;
        if (x1 <= bx0 || x0 >= bx1 || y1 <= by0 || y0 >= by1)
            continue;
        sx = gap(x, x0, x1);
        sy = gap(y, y0, y1);
        if (sx < 0.0 && sy < 0.0) {
            out[0] = out[2] = x;
            out[1] = out[3] = y;
            return;
        }
        if (sx >= sy) {
            if (x <= x0)
                bx1 = x0;
            else
                bx0 = x1;
        } else if (y <= y0) {
            by1 = y0;
        } else {
            by0 = y1;
        }
    }
    out[0] = bx0;
    out[1] = by0;
    out[2] = bx1;
    out[3] = by1;
}

void aj_begin_interval(aj_dyn *d)
{
    double reach = d->v_max * d->substeps_per_interval * d->dt * (1.0 + 1e-6) + 1e-6;
    double x = d->x, y = d->y;
    double bx0 = x - reach, by0 = y - reach, bx1 = x + reach, by1 = y + reach;
    int k = 0;
    d->reach[0] = bx0;
    d->reach[1] = by0;
    d->reach[2] = bx1;
    d->reach[3] = by1;
    for (int i = 0; i < d->nrects; i++) {
        const double *w = d->rects + 4 * i;
        if (w[0] < bx1 && bx0 < w[2] && w[1] < by1 && by0 < w[3]) {
            for (int j = 0; j < 4; j++)
                d->cand[4 * k + j] = w[j];
            k++;
        }
    }
    d->ncand = k;
    free_box(d, x, y, d->box);
    d->box_here = 1;
}

/* Earliest entry of (x, y) + s (dx, dy), s in [0, 1], into an open candidate: returns the
 * candidate's index or -1; *s_out, *axis_x, *axis_y as Dynamics._segment_hit. */
static int segment_hit(const aj_dyn *d, double x, double y, double dx, double dy,
                       double *s_out, int *axis_x, int *axis_y)
{
    double ex = x + dx, ey = y + dy, best = INFINITY;
    int result = -1;
    for (int i = 0; i < d->ncand; i++) {
        const double *w = d->cand + 4 * i;
        double x0 = w[0], y0 = w[1], x1 = w[2], y1 = w[3], tx0, tx1, ty0, ty1, te, tl;
        if (dx >= 0.0) {
            if (ex <= x0 || x >= x1)
                continue;
        } else if (x <= x0 || ex >= x1) {
            continue;
        }
        if (dy >= 0.0) {
            if (ey <= y0 || y >= y1)
                continue;
        } else if (y <= y0 || ey >= y1) {
            continue;
        }
        slab(x, dx, x0, x1, &tx0, &tx1);
        slab(y, dy, y0, y1, &ty0, &ty1);
        te = tx0 > ty0 ? tx0 : ty0;
        tl = tx1 < ty1 ? tx1 : ty1;
        if (te < tl && te < best) {
            best = te;
            result = i;
            *axis_x = tx0 >= ty0;
            *axis_y = ty0 >= tx0;
        }
    }
    if (result >= 0)
        *s_out = best > 0.0 ? best : 0.0;
    return result;
}

/* One substep with wall tests (Dynamics._swept_substep); returns 0, or -1 when the impact
 * buffer is full. */
static int swept_substep(aj_dyn *d, double x, double y, double vx, double vy, double ax,
                         double ay, double dt, double *out)
{
    double v_max = d->v_max, v_max2 = v_max * v_max, remaining = dt;
    for (int c = 0; c < AJ_MAX_CONTACTS; c++) {
        double nvx = vx + ax * remaining, nvy = vy + ay * remaining;
        double s2 = nvx * nvx + nvy * nvy, dx, dy, s, cvx, cvy, sgn_x, sgn_y, app_x, app_y;
        int axis_x = 0, axis_y = 0, hit;
        const double *rect;
        if (s2 > v_max2) {
            double f = v_max / sqrt(s2);
            nvx *= f;
            nvy *= f;
        }
        dx = 0.5 * (vx + nvx) * remaining;
        dy = 0.5 * (vy + nvy) * remaining;
        hit = segment_hit(d, x, y, dx, dy, &s, &axis_x, &axis_y);
        if (hit < 0) {
            out[0] = x + dx;
            out[1] = y + dy;
            out[2] = nvx;
            out[3] = nvy;
            return 0;
        }
        rect = d->cand + 4 * hit;
        x += s * dx;
        y += s * dy;
        cvx = vx + s * (nvx - vx);
        cvy = vy + s * (nvy - vy);
        if (axis_x)
            x = dx > 0.0 ? rect[0] : rect[2];
        if (axis_y)
            y = dy > 0.0 ? rect[1] : rect[3];
        sgn_x = dx > 0.0 ? 1.0 : -1.0;
        sgn_y = dy > 0.0 ? 1.0 : -1.0;
        /* Dynamics._contact */
        app_x = axis_x ? cvx * sgn_x : 0.0;
        app_y = axis_y ? cvy * sgn_y : 0.0;
        if (app_x > d->contact_speed || app_y > d->contact_speed) {
            double e = d->restitution;
            if (d->nimpacts >= d->max_impacts)
                return -1;
            double *impact = d->impacts + 3 * d->nimpacts++;
            impact[0] = sqrt(cvx * cvx + cvy * cvy);
            if (app_x >= app_y) { /* the wall's side, as in Dynamics._contact */
                impact[1] = app_x;
                impact[2] = sgn_x > 0.0 ? 1.0 : 3.0; /* RIGHT : LEFT */
            } else {
                impact[1] = app_y;
                impact[2] = sgn_y > 0.0 ? 0.0 : 2.0; /* UP : DOWN */
            }
            if (axis_x && app_x > 0.0)
                cvx = -e * cvx;
            if (axis_y && app_y > 0.0)
                cvy = -e * cvy;
        } else {
            d->resting++;
            if (axis_x) {
                cvx = 0.0;
                if (ax * sgn_x > 0.0)
                    ax = 0.0;
            }
            if (axis_y) {
                cvy = 0.0;
                if (ay * sgn_y > 0.0)
                    ay = 0.0;
            }
        }
        vx = cvx;
        vy = cvy;
        remaining *= 1.0 - s;
        if (remaining <= 0.0) {
            out[0] = x;
            out[1] = y;
            out[2] = vx;
            out[3] = vy;
            return 0;
        }
    }
    d->stalls++;
    out[0] = x;
    out[1] = y;
    out[2] = 0.0;
    out[3] = 0.0;
    return 0;
}

/* Up to n substeps (Dynamics._advance_substep): returns the substeps done, or -1 when the
 * impact buffer overflowed (then the state is not written back). */
int aj_advance(aj_dyn *d, int n)
{
    double x = d->x, y = d->y, vx = d->vx, vy = d->vy, ax = d->ax, ay = d->ay;
    double dt = d->dt, half_dt = 0.5 * dt, dvx = ax * dt, dvy = ay * dt;
    double v_max = d->v_max, v_max2 = v_max * v_max, drag = d->drag, ex = ax, ey = ay;
    double bx0 = d->box[0], by0 = d->box[1], bx1 = d->box[2], by1 = d->box[3];
    double gx0 = d->goal[0], gy0 = d->goal[1], gx1 = d->goal[2], gy1 = d->goal[3];
    int box_here = d->box_here, done = 0;
    int goal_near = gx0 <= d->reach[2] && d->reach[0] <= gx1 && gy0 <= d->reach[3]
                    && d->reach[1] <= gy1;
    d->nimpacts = d->resting = d->stalls = d->reached = 0;
    while (done < n) {
        double nvx, nvy, s2, nx, ny;
        if (drag != 0.0) {
            ex = ax - drag * vx;
            ey = ay - drag * vy;
            dvx = ex * dt;
            dvy = ey * dt;
        }
        nvx = vx + dvx;
        nvy = vy + dvy;
        s2 = nvx * nvx + nvy * nvy;
        if (s2 > v_max2) {
            double f = v_max / sqrt(s2);
            nvx *= f;
            nvy *= f;
        }
        nx = x + (vx + nvx) * half_dt;
        ny = y + (vy + nvy) * half_dt;
        if (bx0 <= nx && nx <= bx1 && by0 <= ny && ny <= by1) {
            box_here = 0;
        } else {
            double box[4];
            if (!box_here) {
                free_box(d, x, y, box);
                bx0 = box[0];
                by0 = box[1];
                bx1 = box[2];
                by1 = box[3];
            }
            if (bx0 <= nx && nx <= bx1 && by0 <= ny && ny <= by1) {
                box_here = 0;
            } else {
                double out[4];
                if (swept_substep(d, x, y, vx, vy, ex, ey, dt, out) < 0)
                    return -1;
                nx = out[0];
                ny = out[1];
                nvx = out[2];
                nvy = out[3];
                free_box(d, nx, ny, box);
                bx0 = box[0];
                by0 = box[1];
                bx1 = box[2];
                by1 = box[3];
                box_here = 1;
            }
        }
        x = nx;
        y = ny;
        vx = nvx;
        vy = nvy;
        done++;
        if (goal_near && gx0 <= x && x <= gx1 && gy0 <= y && y <= gy1) {
            d->reached = 1;
            break;
        }
    }
    d->x = x;
    d->y = y;
    d->vx = vx;
    d->vy = vy;
    d->box[0] = bx0;
    d->box[1] = by0;
    d->box[2] = bx1;
    d->box[3] = by1;
    d->box_here = box_here;
    return done;
}

/* sensors.RangeSensor.ranges: out = (up, right, down, left) from the body surface, capped;
 * walls: nwalls x (x0, y0, x1, y1), not inflated. With round32 each range is rounded to the
 * nearest float32 (env.f32: the C double -> float conversion, as struct.pack('f')). */
/* The beams ahead and behind of v on one axis past a wall across them (sensors._beams). */
static void beams(double v, double lo, double hi, double *ahead, double *behind)
{
    if (lo >= v) {
        if (lo - v < *ahead)
            *ahead = lo - v;
    } else if (hi <= v) {
        if (v - hi < *behind)
            *behind = v - hi;
    } else {
        *ahead = *behind = 0.0;
    }
}

void aj_ranges(const double *walls, int nwalls, double width, double height, double r,
               double cap, double x, double y, int round32, double *out)
{
    double up = height - y, right = width - x, down = y, left = x;
    for (int i = 0; i < nwalls; i++) {
        const double *w = walls + 4 * i;
        double x0 = w[0], y0 = w[1], x1 = w[2], y1 = w[3];
        if (x0 <= x && x <= x1) /* across the vertical beams */
            beams(y, y0, y1, &up, &down);
        if (y0 <= y && y <= y1) /* across the horizontal beams */
            beams(x, x0, x1, &right, &left);
    }
    out[0] = up;
    out[1] = right;
    out[2] = down;
    out[3] = left;
    for (int k = 0; k < 4; k++) {
        double v = out[k] - r;
        v = 0.0 > v ? 0.0 : v;   /* max(v, 0.0) */
        v = cap < v ? cap : v;   /* min(v, cap) */
        out[k] = round32 ? (double)(float)v : v;
    }
}
