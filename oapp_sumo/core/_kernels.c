/* Compiled kernels of the pure-maths layer: no SUMO, no numpy C API (buffers only).
 *
 * follow: the local path of PF planners, the recurrence of
 * oapp_sumo.core.potential.PathField.follow_reference (paper Eq. 6 at each path point, with
 * Eqs. 2-4 of the road and the obstacles), bit for bit: the same operations in the same
 * order in IEEE double precision, libm where the reference calls Python's math module, and
 * numpy's own exp (called back, passed in) where the reference calls numpy's. Built with
 * -ffp-contract=off (no multiply-add is fused), -fno-fast-math, and sin and cos as plain
 * calls (-fno-builtin-sin/-cos: the compiler would merge a pair into sincos, whose results
 * the C library need not make those of sin and cos).
 *
 * frenet: the projection of arrays of points onto a road's reference line,
 * oapp_sumo.core.frames.Centerline._frenet_pruned / _frenet_chunk, up to numpy's arctan2.
 *
 * occlusion_rays, occlusion_intervals, occlusion_union: oapp_sumo.core.occlusion's
 * compute_occlusion between its numpy trigonometry (the corners' angles, the intervals and
 * depth-test coefficients; the pairs, depth test and union of hidden angular intervals).
 *
 * bicycle_step: the dynamic bicycle model's RK4 step, oapp_sumo.core.dynamics.step_reference.
 *
 * rss_state: the RSS state of one ego against arrays of obstacles, rss.rss_state.
 *
 * boxes_overlap: our collision check of oriented boxes, geometry.boxes_overlap_reference.
 *
 * perception_labels: one update of perception.Perception's label state machine.
 *
 * road_rows: the cross-section of route_road.RouteRoad at positions along the route.
 *
 * speed_ahead: the speed from which the ego can slow to what the road ahead allows,
 * route_road.speed_ahead_mps.
 *
 * path_projection: the tracking controller's projection onto its path,
 * control.TrackingController.command.
 *
 * to_world: road-frame points to the world frame, frames.Centerline.to_world.
 *
 * Units: road frame, metres (x along, y left), radians counter-clockwise; forces in field
 * units per metre.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>

/* A C-contiguous buffer of doubles and its length. */
typedef struct {
    Py_buffer view;
    Py_ssize_t n;
} Buf;

static int get_buf(PyObject *obj, Buf *b, const char *fmt, Py_ssize_t itemsize, int writable,
                   const char *name)
{
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, &b->view, flags) < 0)
        return -1;
    const char *f = b->view.format ? b->view.format : "B";
    if (*f == '<' || *f == '=' || *f == '@')
        f++;
    /* 'l' and 'q' of one size are one type (numpy's int64 is 'l' on Linux, 'q' on Windows) */
    int wide = (*f == 'l' || *f == 'q') && (*fmt == 'l' || *fmt == 'q') && !f[1] && !fmt[1];
    if (b->view.itemsize != itemsize || (strcmp(f, fmt) != 0 && !wide)) {
        PyErr_Format(PyExc_TypeError, "%s: a contiguous buffer of '%s' (%zd bytes) expected, got "
                     "'%s' (%zd bytes)", name, fmt, itemsize, f, b->view.itemsize);
        PyBuffer_Release(&b->view);
        return -1;
    }
    b->n = b->view.len / itemsize;
    return 0;
}

/* get_buf of a table: two dimensions, ``rows`` rows (a transposed table is refused). */
static int get_table(PyObject *obj, Buf *b, Py_ssize_t rows, const char *name)
{
    if (get_buf(obj, b, "d", 8, 0, name) < 0)
        return -1;
    if (b->view.ndim != 2 || b->view.shape == NULL || b->view.shape[0] != rows) {
        PyErr_Format(PyExc_ValueError, "%s: a table of %zd rows expected", name, rows);
        PyBuffer_Release(&b->view);
        return -1;
    }
    return 0;
}

/* get_buf of objs[0..count) into b[] (bufs[i] = &b[i], for release()): the first n_out
 * writable; fmts and sizes per buffer, or NULL for doubles. *got counts the buffers taken. */
static int get_bufs(PyObject **objs, Buf *b, Buf **bufs, int count, int n_out,
                    const char *const *names, const char *const *fmts,
                    const Py_ssize_t *sizes, int *got)
{
    for (*got = 0; *got < count; (*got)++) {
        int i = *got;
        bufs[i] = &b[i];
        if (get_buf(objs[i], &b[i], fmts ? fmts[i] : "d", fmts ? sizes[i] : 8, i < n_out,
                    names[i]) < 0)
            return -1;
    }
    return 0;
}

/* Release the first ``got`` of ``bufs`` (those a function has taken so far). */
static void release(Buf **bufs, int got)
{
    for (int i = 0; i < got; i++)
        PyBuffer_Release(&bufs[i]->view);
}

/* numpy's np.nan: the positive quiet NaN (Py_NAN is not that on every Python). */
#define QNAN ((double)NAN)

/* Python's max(a, b) and min(a, b) for floats: the first argument unless the second
 * compares greater (smaller). */
static inline double py_max(double a, double b) { return b > a ? b : a; }
static inline double py_min(double a, double b) { return b < a ? b : a; }

/* numpy's pairwise summation of a contiguous double array (its loops_utils.h). */
static double pairwise_sum(const double *a, Py_ssize_t n)
{
    if (n < 8) {
        double res = -0.0;
        for (Py_ssize_t i = 0; i < n; i++)
            res += a[i];
        return res;
    }
    if (n <= 128) {
        double r[8];
        Py_ssize_t i;
        for (int j = 0; j < 8; j++)
            r[j] = a[j];
        for (i = 8; i < n - (n % 8); i += 8)
            for (int j = 0; j < 8; j++)
                r[j] += a[i + j];
        double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for (; i < n; i++)
            res += a[i];
        return res;
    }
    Py_ssize_t n2 = n / 2;
    n2 -= n2 % 8;
    return pairwise_sum(a, n2) + pairwise_sum(a + n2, n - n2);
}

/* float(np.sum(a)) of a float64 array of n elements: the identity 0.0 plus the pairwise sum
 * (tests/test_kernels.py checks this against numpy). */
static double numpy_sum(const double *a, Py_ssize_t n)
{
    return 0.0 + pairwise_sum(a, n);
}

/* Parameters of the field, in the order PathField._kernel_params packs them. */
enum {
    P_FA, P_FX_FLOOR, P_HEADING_MAX, P_XI, P_D_MIN, P_D_0, P_AMP, P_INV_2S2, P_ROUTE_FORCE,
    P_ROUTE_WIDTH, P_EGO_WIDTH, P_EPS, P_K_EXP, P_SCALE, P_OUTSIDE_Q, P_COUNT
};
/* Columns of one road section: y_lower, y_upper, target_y (NaN: none), route_pull, first
 * and end index of its markings. */
enum { S_LOWER, S_UPPER, S_TARGET, S_PULL, S_MARK_LO, S_MARK_HI, S_COUNT };

/* d(potential)/d(clearance) of one road edge (potential._edge_scalar). */
static double edge_du(double d, const double *p)
{
    double d_0 = p[P_D_0];
    int has_cutoff = !isnan(d_0);
    if (has_cutoff && d >= d_0)
        return 0.0;
    double inv0 = has_cutoff ? 1.0 / d_0 : 0.0;
    double dc = d > p[P_D_MIN] ? d : p[P_D_MIN];
    double core = 1.0 / dc - inv0;
    return -p[P_XI] * core / (dc * dc);
}

/* theta_des of Eq. 6 at (x, y) at path point k, on road section sec
 * (potential.PathField.heading). Returns -1 with a Python error set on failure. */
static int field_heading(double x, double y, const double *sec, const double *marks,
                         double t_k, const double *obst, Py_ssize_t n_obst, const double *p,
                         PyObject *np_exp, double *fox, double *foy, double *out)
{
    double half_w = 0.5 * p[P_EGO_WIDTH];
    double du_l = edge_du(y - sec[S_LOWER] - half_w, p);
    double du_u = edge_du(sec[S_UPPER] - y - half_w, p);
    double f_edge = -(du_l - du_u);
    double du = 0.0;
    double inv_2s2 = p[P_INV_2S2];
    for (Py_ssize_t m = (Py_ssize_t)sec[S_MARK_LO]; m < (Py_ssize_t)sec[S_MARK_HI]; m++) {
        double dy = y - marks[m];
        double g = p[P_AMP] * exp(-dy * dy * inv_2s2);
        du -= 2.0 * inv_2s2 * dy * g;
    }
    double f_div = -du;
    double f_route = 0.0;
    if (!isnan(sec[S_TARGET]) && sec[S_PULL] != 0.0 && p[P_ROUTE_FORCE] != 0.0)
        f_route = sec[S_PULL] * p[P_ROUTE_FORCE] * tanh((sec[S_TARGET] - y) / p[P_ROUTE_WIDTH]);
    double fx, fy;
    if (n_obst == 0) {
        fx = p[P_FA];
        fy = f_edge + f_div + f_route;
    } else {
        const double *x0 = obst, *y0 = obst + n_obst, *vx = obst + 2 * n_obst;
        const double *vy = obst + 3 * n_obst, *ax = obst + 4 * n_obst, *ay = obst + 5 * n_obst;
        const double *wx = obst + 6 * n_obst, *wy = obst + 7 * n_obst;
        double eps = p[P_EPS], k_exp = p[P_K_EXP], scale = p[P_SCALE];
        int count = 0;
        double t0x = 0.0, t0y = 0.0, t1x = 0.0, t1y = 0.0;
        Py_ssize_t first_j = -1;
        /* Every obstacle: those the reference culls lie outside their ellipse (q >= 1 + 2e-9
         * at least), where q's test skips them here too. */
        for (Py_ssize_t i = 0; i < n_obst; i++) {
            double dx = x - (x0[i] + vx[i] * t_k);
            double dy = y - (y0[i] + vy[i] * t_k);
            double qx = dx / ax[i];
            double qy = dy / ay[i];
            double q = qx * qx + qy * qy;
            if (q >= p[P_OUTSIDE_Q])
                continue;
            PyObject *arg = PyFloat_FromDouble(-k_exp * q);
            if (arg == NULL)
                return -1;
            PyObject *res = PyObject_CallOneArg(np_exp, arg);
            Py_DECREF(arg);
            if (res == NULL)
                return -1;
            double e = PyFloat_AsDouble(res);
            Py_DECREF(res);
            if (e == -1.0 && PyErr_Occurred())
                return -1;
            if (!(e > eps))
                continue;
            double common = -scale * e * k_exp * 2.0;
            double gx = common * dx / (ax[i] * ax[i]);
            double gy = common * dy / (ay[i] * ay[i]);
            double tx = -wx[i] * gx, ty = -wy[i] * gy;
            Py_ssize_t j = i;
            if (count == 0) {
                t0x = tx;
                t0y = ty;
                first_j = j;
            } else if (count == 1) {
                t1x = tx;
                t1y = ty;
                /* the zero-filled arrays, for a third term */
                fox[first_j] = t0x;
                foy[first_j] = t0y;
                fox[j] = tx;
                foy[j] = ty;
            } else {
                fox[j] = tx;
                foy[j] = ty;
            }
            count++;
        }
        double sx, sy;
        if (count == 0) {
            sx = sy = 0.0;
        } else if (count == 1) {
            sx = t0x;
            sy = t0y;
        } else if (count == 2) {
            sx = t0x + t1x;
            sy = t0y + t1y;
        } else {
            sx = numpy_sum(fox, n_obst);
            sy = numpy_sum(foy, n_obst);
        }
        if (count >= 2) /* back to zeros for the next point */
            for (Py_ssize_t i = 0; i < n_obst; i++) {
                fox[i] = 0.0;
                foy[i] = 0.0;
            }
        fx = p[P_FA] + sx;
        fy = f_edge + f_div + f_route + sy;
    }
    double theta = atan2(fy, py_max(fx, p[P_FX_FLOOR]));
    *out = py_min(py_max(theta, -p[P_HEADING_MAX]), p[P_HEADING_MAX]);
    return 0;
}

PyDoc_STRVAR(follow_doc,
"follow(out, t, obst, n_obst, params, sec_x, sec, marks, np_exp, x, y, heading, step_m,\n"
"       turn_max, lo, hi) -> None\n\n"
"The local path's points into out (3, n) float64: x [m], y [m], heading [rad] (see\n"
"PathField.follow_reference; the arrays are packed by PathField.follow).");

static PyObject *follow(PyObject *Py_UNUSED(self), PyObject *args)
{
    PyObject *o_out, *o_t, *o_obst, *o_params, *o_sec_x, *o_sec, *o_marks, *np_exp;
    Py_ssize_t n_obst;
    double x, y, heading, step_m, turn_max, lo, hi;
    if (!PyArg_ParseTuple(args, "OOOnOOOOOddddddd", &o_out, &o_t, &o_obst, &n_obst,
                          &o_params, &o_sec_x, &o_sec, &o_marks, &np_exp, &x, &y, &heading,
                          &step_m, &turn_max, &lo, &hi))
        return NULL;
    Buf out, tb, obst, params, sec_x, sec, marks;
    int got = 0;
    PyObject *result = NULL;
    double *fox = NULL;
    if (get_buf(o_out, &out, "d", 8, 1, "out") < 0)
        goto done;
    got = 1;
    if (get_buf(o_t, &tb, "d", 8, 0, "t") < 0)
        goto done;
    got = 2;
    if (get_table(o_obst, &obst, 8, "obst") < 0)
        goto done;
    got = 3;
    if (get_buf(o_params, &params, "d", 8, 0, "params") < 0)
        goto done;
    got = 4;
    if (get_buf(o_sec_x, &sec_x, "d", 8, 0, "sec_x") < 0)
        goto done;
    got = 5;
    if (get_buf(o_sec, &sec, "d", 8, 0, "sec") < 0)
        goto done;
    got = 6;
    if (get_buf(o_marks, &marks, "d", 8, 0, "marks") < 0)
        goto done;
    got = 7;
    Py_ssize_t n = out.n / 3;
    Py_ssize_t m = sec_x.n;
    if (out.n != 3 * n || tb.n != n || n_obst < 0 || obst.n != 8 * n_obst ||
        params.n != P_COUNT || m < 1 || sec.n != S_COUNT * m) {
        PyErr_SetString(PyExc_ValueError, "follow: inconsistent array sizes");
        goto done;
    }
    const double *sc = (const double *)sec.view.buf;
    for (Py_ssize_t i = 0; i < m; i++) {
        double a = sc[i * S_COUNT + S_MARK_LO], b = sc[i * S_COUNT + S_MARK_HI];
        if (!(a >= 0.0 && a <= b && b <= (double)marks.n)) {
            PyErr_SetString(PyExc_ValueError, "follow: marking indices out of range");
            goto done;
        }
    }
    if (n_obst) {
        fox = PyMem_Calloc(2 * (size_t)n_obst, sizeof(double));
        if (fox == NULL) {
            PyErr_NoMemory();
            goto done;
        }
    }
    double *xs = (double *)out.view.buf, *ys = xs + n, *yaws = xs + 2 * n;
    const double *sx = (const double *)sec_x.view.buf;
    const double *p = (const double *)params.view.buf;
    for (Py_ssize_t k = 0; k < n; k++) {
        if (k) {
            x += step_m * cos(heading);
            y += step_m * sin(heading);
            /* RoadCorridor.at: bisect_right(x_m, x) - 1, at least 0 */
            Py_ssize_t i = 0;
            while (i < m && !(x < sx[i])) /* bisect_right's test: NaN goes to the end */
                i++;
            i = i > 0 ? i - 1 : 0;
            double field;
            if (field_heading(x, y, sc + i * S_COUNT, (const double *)marks.view.buf,
                              ((const double *)tb.view.buf)[k], (const double *)obst.view.buf,
                              n_obst, p, np_exp, fox, fox ? fox + n_obst : NULL, &field) < 0)
                goto done;
            double target = py_min(py_max(field, lo), hi);
            heading += py_max(-turn_max, py_min(turn_max, target - heading));
        }
        xs[k] = x;
        ys[k] = y;
        yaws[k] = heading;
    }
    result = Py_None;
    Py_INCREF(result);
done:
    PyMem_Free(fox);
    Buf *bufs[] = {&out, &tb, &obst, &params, &sec_x, &sec, &marks};
    release(bufs, got);
    return result;
}

/* ------------------------------------------------------------------ world -> Frenet
 * frenet: Centerline._frenet_pruned (blocks of segments, pruned by their rectangles) and
 * Centerline._frenet_chunk (every segment) for arrays of points, up to the heading, which
 * the caller takes with numpy's arctan2 from the normal returned here. Which block of equal
 * bounds seeds the search does not change the answer (every block within the bound is
 * solved again in order), nor does the pruning's slack except at rounding distance. */

/* Rows of the segment table (Centerline._kernel_segments) and the block table. */
enum {
    G_X0, G_Y0, G_N0X, G_N0Y, G_DNX, G_DNY, G_QA, G_QB0, G_EX, G_EY, G_S0, G_LEN, G_COUNT
};
enum { K_OX, K_OY, K_UX, K_UY, K_LO0, K_LO1, K_HI0, K_HI1, K_COUNT };
/* The line's scalars (Centerline._kernel_scalars). */
enum {
    L_X0, L_Y0, L_N0X, L_N0Y, L_X1, L_Y1, L_N1X, L_N1Y, L_LENGTH, L_PRUNE_FACTOR, L_PRUNE_ABS,
    L_BLOCK, L_ALL, L_COUNT
};

/* numpy's maximum/minimum of two doubles without NaNs; which zero they return does not
 * matter where they are used (a square, or a square root that only decides t = inf) */
static inline double np_max(double a, double b) { return a >= b ? a : b; }
static inline double np_min(double a, double b) { return a <= b ? a : b; }
/* np.clip(x, lo, hi): max(x, lo) then min(., hi), the bound where equal (+0.0 for -0.0) */
static inline double np_clip(double x, double lo, double hi)
{
    x = x > lo ? x : lo;
    return x < hi ? x : hi;
}

typedef struct {
    double score, t, nx, ny, d;
    Py_ssize_t seg;
} Hit;

/* _pair_terms of one point (px, py) on segment i; the score is |d| where t is valid, else
 * inf. */
static inline void solve_pair(const double *g, Py_ssize_t n_seg, Py_ssize_t i, double px,
                              double py, Hit *h)
{
    double wx = px - g[G_X0 * n_seg + i];
    double wy = py - g[G_Y0 * n_seg + i];
    double n0x = g[G_N0X * n_seg + i], n0y = g[G_N0Y * n_seg + i];
    double dnx = g[G_DNX * n_seg + i], dny = g[G_DNY * n_seg + i];
    double qa = g[G_QA * n_seg + i];
    double qb = (wx * dny - wy * dnx) + g[G_QB0 * n_seg + i];
    double qc = wx * n0y - wy * n0x;
    double disc = sqrt(np_max(qb * qb - 4.0 * qa * qc, 0.0));
    double denom = disc - qb;
    double t = denom > 0.0 ? 2.0 * qc / denom : INFINITY;
    int valid = (t >= -1e-12) & (t <= 1.0 + 1e-12);
    t = np_clip(valid ? t : 0.0, 0.0, 1.0);
    double nx = n0x + t * dnx;
    double ny = n0y + t * dny;
    double nlen = hypot(nx, ny);
    nx = nx / nlen;
    ny = ny / nlen;
    double d = (wx - t * g[G_EX * n_seg + i]) * nx + (wy - t * g[G_EY * n_seg + i]) * ny;
    h->score = valid ? fabs(d) : INFINITY;
    h->t = t;
    h->nx = nx;
    h->ny = ny;
    h->d = d;
    h->seg = i;
}

/* The first of the smallest scores over segments lo .. hi - 1 into best (which holds the
 * earlier candidates; best->seg < 0: none yet). */
static inline void solve_range(const double *g, Py_ssize_t n_seg, Py_ssize_t lo, Py_ssize_t hi,
                               double px, double py, Hit *best)
{
    Hit h;
    for (Py_ssize_t i = lo; i < hi; i++) {
        solve_pair(g, n_seg, i, px, py, &h);
        if (best->seg < 0 || h.score < best->score)
            *best = h;
    }
}

static inline double block_lb2(const double *k, Py_ssize_t n_blk, Py_ssize_t b, double px,
                               double py)
{
    double wx = px - k[K_OX * n_blk + b];
    double wy = py - k[K_OY * n_blk + b];
    double ux = k[K_UX * n_blk + b], uy = k[K_UY * n_blk + b];
    double along = wx * ux + wy * uy;
    double across = wy * ux - wx * uy;
    double da = np_max(np_max(k[K_LO0 * n_blk + b] - along, along - k[K_HI0 * n_blk + b]), 0.0);
    double dc = np_max(np_max(k[K_LO1 * n_blk + b] - across, across - k[K_HI1 * n_blk + b]), 0.0);
    return da * da + dc * dc;
}

PyDoc_STRVAR(frenet_doc,
"frenet(out, px, py, segments, blocks, scalars, lb2) -> None\n\n"
"Frenet s, d, the unit normal (nx, ny) and which piece holds each point (0 a segment,\n"
"1 the start's extension, 2 the end's) into out (5, n) float64 (Centerline.to_frenet;\n"
"lb2 is scratch of n_blk doubles).");

static PyObject *frenet(PyObject *Py_UNUSED(self), PyObject *args)
{
    PyObject *o_out, *o_px, *o_py, *o_g, *o_k, *o_l, *o_lb2;
    if (!PyArg_ParseTuple(args, "OOOOOOO", &o_out, &o_px, &o_py, &o_g, &o_k, &o_l, &o_lb2))
        return NULL;
    Buf out, bpx, bpy, bg, bk, bl, blb;
    Buf *bufs[] = {&out, &bpx, &bpy, &bg, &bk, &bl, &blb};
    PyObject *objs[] = {o_out, o_px, o_py, o_g, o_k, o_l, o_lb2};
    const char *names[] = {"out", "px", "py", "segments", "blocks", "scalars", "lb2"};
    int got = 0;
    PyObject *result = NULL;
    for (; got < 7; got++) {
        int r = got == 3   ? get_table(objs[got], bufs[got], G_COUNT, names[got])
                : got == 4 ? get_table(objs[got], bufs[got], K_COUNT, names[got])
                           : get_buf(objs[got], bufs[got], "d", 8, got == 0 || got == 6,
                                     names[got]);
        if (r < 0)
            goto done;
    }
    Py_ssize_t n = bpx.n;
    Py_ssize_t n_seg = bg.n / G_COUNT;
    Py_ssize_t n_blk = bk.n / K_COUNT;
    const double *L = (const double *)bl.view.buf;
    if (bpy.n != n || out.n != 5 * n || bg.n != G_COUNT * n_seg || n_seg < 1 ||
        bk.n != K_COUNT * n_blk || bl.n != L_COUNT || blb.n < n_blk) {
        PyErr_SetString(PyExc_ValueError, "frenet: inconsistent array sizes");
        goto done;
    }
    Py_ssize_t block = (Py_ssize_t)L[L_BLOCK];
    int all = L[L_ALL] != 0.0;
    if (!all && (block < 1 || n_blk < 1 || (n_seg + block - 1) / block != n_blk)) {
        PyErr_SetString(PyExc_ValueError, "frenet: blocks do not cover the segments");
        goto done;
    }
    const double *px = (const double *)bpx.view.buf, *py = (const double *)bpy.view.buf;
    const double *g = (const double *)bg.view.buf, *k = (const double *)bk.view.buf;
    double *lb2 = (double *)blb.view.buf;
    double *o_s = (double *)out.view.buf, *o_d = o_s + n, *o_nx = o_s + 2 * n;
    double *o_ny = o_s + 3 * n, *o_use = o_s + 4 * n;
    double length = L[L_LENGTH];
    for (Py_ssize_t q = 0; q < n; q++) {
        double x = px[q], y = py[q];
        /* Centerline._extensions */
        double ax = x - L[L_X0], ay = y - L[L_Y0], bx = x - L[L_X1], by = y - L[L_Y1];
        double s_start = ax * L[L_N0Y] - ay * L[L_N0X];
        double d_start = ax * L[L_N0X] + ay * L[L_N0Y];
        double s_end = length + bx * L[L_N1Y] - by * L[L_N1X];
        double d_end = bx * L[L_N1X] + by * L[L_N1Y];
        Hit best = {0.0, 0.0, 0.0, 0.0, 0.0, -1};
        if (all) {
            solve_range(g, n_seg, 0, n_seg, x, y, &best);
        } else {
            Py_ssize_t seed = 0;
            for (Py_ssize_t b = 0; b < n_blk; b++) {
                lb2[b] = block_lb2(k, n_blk, b, x, y);
                if (lb2[b] < lb2[seed])
                    seed = b;
            }
            Py_ssize_t end = (seed + 1) * block < n_seg ? (seed + 1) * block : n_seg;
            solve_range(g, n_seg, seed * block, end, x, y, &best);
            double ub = np_min(best.score, s_start < 0.0 ? fabs(d_start) : INFINITY);
            ub = np_min(ub, s_end > length ? fabs(d_end) : INFINITY);
            double reach = ub * L[L_PRUNE_FACTOR] + L[L_PRUNE_ABS];
            double reach2 = reach * reach;
            int more = 0;
            for (Py_ssize_t b = 0; b < n_blk && !more; b++)
                more = b != seed && lb2[b] <= reach2;
            if (more) { /* every block within reach, the seed again among them, in order */
                best.seg = -1;
                for (Py_ssize_t b = 0; b < n_blk; b++)
                    if (b == seed || lb2[b] <= reach2) {
                        Py_ssize_t e = (b + 1) * block < n_seg ? (b + 1) * block : n_seg;
                        solve_range(g, n_seg, b * block, e, x, y, &best);
                    }
            }
        }
        Py_ssize_t i = best.seg;
        double s = g[G_S0 * n_seg + i] + best.t * g[G_LEN * n_seg + i];
        double d = best.d, best_abs = best.score, use = 0.0;
        /* Centerline._with_extensions */
        int use_start = (s_start < 0.0) & (fabs(d_start) < best_abs);
        if (use_start)
            best_abs = fabs(d_start);
        int use_end = (s_end > length) & (fabs(d_end) < best_abs);
        if (use_end) {
            s = s_end;
            d = d_end;
            use = 2.0;
        } else if (use_start) {
            s = s_start;
            d = d_start;
            use = 1.0;
        }
        o_s[q] = s;
        o_d[q] = d;
        o_nx[q] = best.nx;
        o_ny[q] = best.ny;
        o_use[q] = use;
    }
    result = Py_None;
    Py_INCREF(result);
done:
    release(bufs, got);
    return result;
}

/* ------------------------------------------------------------------------ occlusion
 * occlusion_union: the second half of oapp_sumo.core.occlusion.compute_occlusion
 * (_hidden_reference): the pairs of boxes whose angular intervals overlap, the depth test
 * on one ray inside each common interval, and the union of the hidden intervals per target
 * (a stable sort by key, a running maximum, contributions summed in that order). */

/* Rows of the per-box table (occlusion._occlusion_kernels). */
enum { B_MID, B_HALF, B_LOX, B_HIX, B_LOY, B_HIY, B_VALID, B_C0, B_C1, B_C2, B_C3, B_COUNT };

/* numpy's np.minimum / np.maximum of two doubles without NaNs: the second where equal (the
 * zero it returns for -0.0 and 0.0) */
static inline double npx_min(double a, double b) { return a < b ? a : b; }
static inline double npx_max(double a, double b) { return a > b ? a : b; }

PyDoc_STRVAR(occlusion_rays_doc,
"occlusion_rays(num, den, scratch, boxes, cx, cy, cos2, sin2, signs) -> None\n\n"
"The first half of occlusion.compute_occlusion after its numpy trigonometry: for boxes\n"
"(n, 5) with centres (cx, cy) [m] relative to the sensor, cos2 and sin2 (2, n) of their\n"
"headings (row 0) and of the headings relative to the centre directions (row 1), signs\n"
"(4, 2) the corner offsets: num and den (4, n), the arguments of the corners' arctan2;\n"
"scratch (4, n) the sensor in each box frame (ox, oy) and its gaps beyond the sides\n"
"(gx, gy) [m].");

static PyObject *occlusion_rays(PyObject *Py_UNUSED(self), PyObject *args)
{
    PyObject *o[9];
    if (!PyArg_ParseTuple(args, "OOOOOOOOO", &o[0], &o[1], &o[2], &o[3], &o[4], &o[5], &o[6],
                          &o[7], &o[8]))
        return NULL;
    static const char *names[] = {"num", "den", "scratch", "boxes", "cx", "cy", "cos2", "sin2",
                                  "signs"};
    Buf b[9];
    Buf *bufs[9];
    int got = 0;
    PyObject *result = NULL;
    if (get_bufs(o, b, bufs, 9, 3, names, NULL, NULL, &got) < 0)
        goto done;
    Py_ssize_t n = b[4].n;
    if (b[0].n != 4 * n || b[1].n != 4 * n || b[2].n != 4 * n || b[3].n != 5 * n ||
        b[5].n != n || b[6].n != 2 * n || b[7].n != 2 * n || b[8].n != 8) {
        PyErr_SetString(PyExc_ValueError, "occlusion_rays: inconsistent array sizes");
        goto done;
    }
    double *num = (double *)b[0].view.buf, *den = (double *)b[1].view.buf;
    double *sc = (double *)b[2].view.buf;
    const double *bx = (const double *)b[3].view.buf;
    const double *cx = (const double *)b[4].view.buf, *cy = (const double *)b[5].view.buf;
    const double *c2 = (const double *)b[6].view.buf, *s2 = (const double *)b[7].view.buf;
    const double *sg = (const double *)b[8].view.buf;
    for (Py_ssize_t i = 0; i < n; i++) {
        double len = bx[5 * i + 2], wid = bx[5 * i + 3];
        double ch = c2[i], sh = s2[i], cr = c2[n + i], sr = s2[n + i];
        double ox = -(ch * cx[i] + sh * cy[i]);
        double oy = sh * cx[i] - ch * cy[i];
        sc[i] = ox;
        sc[n + i] = oy;
        sc[2 * n + i] = fabs(ox) - 0.5 * len;
        sc[3 * n + i] = fabs(oy) - 0.5 * wid;
        double hyp = hypot(cx[i], cy[i]);
        for (int c = 0; c < 4; c++) {
            double lx = sg[2 * c] * len, ly = sg[2 * c + 1] * wid;
            num[c * n + i] = sr * lx + cr * ly;
            den[c * n + i] = hyp + cr * lx - sr * ly;
        }
    }
    result = Py_None;
    Py_INCREF(result);
done:
    release(bufs, got);
    return result;
}

PyDoc_STRVAR(occlusion_intervals_doc,
"occlusion_intervals(boxes, angles, rel, phi, scratch, cos2, sin2, contain_tol, pi, two_pi)\n"
"    -> None\n\n"
"The second half: from the corners' angles rel (4, n) [rad] relative to the centre\n"
"directions phi (n,), scratch and cos2, sin2 of occlusion_rays, the per-box table boxes\n"
"(11, n) of occlusion_union but its silhouette directions (rows 2-5, numpy's cos and sin\n"
"of angles), and angles (2, n): the directions of the two silhouette rays [rad].");

static PyObject *occlusion_intervals(PyObject *Py_UNUSED(self), PyObject *args)
{
    PyObject *o[7];
    double tol, pi, two_pi;
    if (!PyArg_ParseTuple(args, "OOOOOOOddd", &o[0], &o[1], &o[2], &o[3], &o[4], &o[5], &o[6],
                          &tol, &pi, &two_pi))
        return NULL;
    static const char *names[] = {"boxes", "angles", "rel", "phi", "scratch", "cos2", "sin2"};
    Buf b[7];
    Buf *bufs[7];
    int got = 0;
    PyObject *result = NULL;
    if (get_bufs(o, b, bufs, 7, 2, names, NULL, NULL, &got) < 0)
        goto done;
    Py_ssize_t n = b[3].n;
    if (b[0].n != B_COUNT * n || b[1].n != 2 * n || b[2].n != 4 * n || b[4].n != 4 * n ||
        b[5].n != 2 * n || b[6].n != 2 * n) {
        PyErr_SetString(PyExc_ValueError, "occlusion_intervals: inconsistent array sizes");
        goto done;
    }
    double *B = (double *)b[0].view.buf, *ang = (double *)b[1].view.buf;
    const double *rel = (const double *)b[2].view.buf, *phi = (const double *)b[3].view.buf;
    const double *sc = (const double *)b[4].view.buf;
    const double *c2 = (const double *)b[5].view.buf, *s2 = (const double *)b[6].view.buf;
    for (Py_ssize_t i = 0; i < n; i++) {
        double ox = sc[i], oy = sc[n + i], gx = sc[2 * n + i], gy = sc[3 * n + i];
        double ch = c2[i], sh = s2[i];
        int valid = gx > tol || gy > tol;
        double r0 = rel[i], r1 = rel[n + i], r2 = rel[2 * n + i], r3 = rel[3 * n + i];
        double lo = npx_min(npx_min(r0, r1), npx_min(r2, r3));
        double hi = npx_max(npx_max(r0, r1), npx_max(r2, r3));
        double mid = phi[i] + 0.5 * (hi + lo);
        mid = mid > pi ? mid - two_pi : (mid <= -pi ? mid + two_pi : mid);
        B[B_MID * n + i] = mid;
        B[B_HALF * n + i] = valid ? 0.5 * (hi - lo) : -4.0;
        B[B_VALID * n + i] = valid ? 1.0 : 0.0;
        ang[i] = phi[i] + lo;
        ang[n + i] = phi[i] + hi;
        double kx = -copysign(1.0, ox) / (gx > 0.0 ? gx : 1.0);
        double ky = -copysign(1.0, oy) / (gy > 0.0 ? gy : 1.0);
        double ax_x = kx * ch, ax_y = kx * sh, ay_x = -ky * sh, ay_y = ky * ch;
        int fx = gx > 0.0, fy = gy > 0.0;
        B[B_C0 * n + i] = fx ? ax_x : ay_x;
        B[B_C1 * n + i] = fx ? ax_y : ay_y;
        B[B_C2 * n + i] = fy ? ay_x : ax_x;
        B[B_C3 * n + i] = fy ? ay_y : ax_y;
    }
    result = Py_None;
    Py_INCREF(result);
done:
    release(bufs, got);
    return result;
}

/* Stable merge sort of idx[0..n) by key[idx] (ties keep their order), tmp of n. */
static void merge_sort(Py_ssize_t *idx, Py_ssize_t *tmp, Py_ssize_t n, const double *key)
{
    if (n < 2)
        return;
    Py_ssize_t h = n / 2;
    merge_sort(idx, tmp, h, key);
    merge_sort(idx + h, tmp, n - h, key);
    Py_ssize_t a = 0, b = h, o = 0;
    while (a < h && b < n)
        tmp[o++] = key[idx[b]] < key[idx[a]] ? idx[b++] : idx[a++];
    while (a < h)
        tmp[o++] = idx[a++];
    while (b < n)
        tmp[o++] = idx[b++];
    memcpy(idx, tmp, (size_t)n * sizeof(Py_ssize_t));
}

PyDoc_STRVAR(occlusion_union_doc,
"occlusion_union(out, boxes, two_pi, pi, tol) -> None\n\n"
"Occluded (1.0/0.0) and visible fraction of each box into out (2, n) float64 from the\n"
"per-box table boxes (11, n) (occlusion._occlusion_kernels).");

static PyObject *occlusion_union(PyObject *Py_UNUSED(self), PyObject *args)
{
    PyObject *o_out, *o_b;
    double two_pi, pi, tol;
    if (!PyArg_ParseTuple(args, "OOddd", &o_out, &o_b, &two_pi, &pi, &tol))
        return NULL;
    Buf out, bb;
    int got = 0;
    PyObject *result = NULL;
    double *ks = NULL, *ke = NULL, *covered = NULL;
    Py_ssize_t *tg = NULL, *order = NULL, *tmp = NULL;
    if (get_buf(o_out, &out, "d", 8, 1, "out") < 0)
        goto done;
    got = 1;
    if (get_table(o_b, &bb, B_COUNT, "boxes") < 0)
        goto done;
    got = 2;
    Py_ssize_t n = bb.n / B_COUNT;
    if (bb.n != B_COUNT * n || out.n != 2 * n) {
        PyErr_SetString(PyExc_ValueError, "occlusion_union: inconsistent array sizes");
        goto done;
    }
    const double *B = (const double *)bb.view.buf;
    const double *mid = B + B_MID * n, *half = B + B_HALF * n;
    const double *lox = B + B_LOX * n, *loy = B + B_LOY * n;
    const double *hix = B + B_HIX * n, *hiy = B + B_HIY * n;
    const double *valid = B + B_VALID * n;
    const double *c0 = B + B_C0 * n, *c1 = B + B_C1 * n, *c2 = B + B_C2 * n, *c3 = B + B_C3 * n;
    size_t cap = 16, count = 0;
    ks = PyMem_Malloc(cap * sizeof(double));
    ke = PyMem_Malloc(cap * sizeof(double));
    tg = PyMem_Malloc(cap * sizeof(Py_ssize_t));
    covered = PyMem_Calloc((size_t)n + 1, sizeof(double));
    if (!ks || !ke || !tg || !covered) {
        PyErr_NoMemory();
        goto done;
    }
    for (Py_ssize_t i = 0; i < n; i++)
        for (Py_ssize_t j = i + 1; j < n; j++) {
            double d = mid[j] - mid[i];
            double h_i = half[i], h_j = half[j];
            double ad = fabs(d);
            if (!(np_min(ad, two_pi - ad) < h_i + h_j))
                continue;
            d = d > pi ? d - two_pi : (d <= -pi ? d + two_pi : d);
            double s = d - h_j, e = d + h_j;
            int lower_is_j = s > -h_i, upper_is_j = e < h_i;
            s = lower_is_j ? s : -h_i;
            e = upper_is_j ? e : h_i;
            Py_ssize_t b_lo = lower_is_j ? j : i, b_hi = upper_is_j ? j : i;
            double ux = lox[b_lo] + hix[b_hi];
            double uy = loy[b_lo] + hiy[b_hi];
            double m_i = np_min(c0[i] * ux + c1[i] * uy, c2[i] * ux + c3[i] * uy);
            double m_j = np_min(c0[j] * ux + c1[j] * uy, c2[j] * ux + c3[j] * uy);
            int i_front = m_i > m_j;
            Py_ssize_t target = i_front ? j : i;
            double shift = (i_front ? d : 0.0) - 4.0 * (double)target;
            if (count == cap) {
                cap *= 2;
                double *a = PyMem_Realloc(ks, cap * sizeof(double));
                if (a)
                    ks = a;
                double *b = a ? PyMem_Realloc(ke, cap * sizeof(double)) : NULL;
                if (b)
                    ke = b;
                Py_ssize_t *c = b ? PyMem_Realloc(tg, cap * sizeof(Py_ssize_t)) : NULL;
                if (!c) {
                    PyErr_NoMemory();
                    goto done;
                }
                tg = c;
            }
            ks[count] = s - shift;
            ke[count] = e - shift;
            tg[count] = target;
            count++;
        }
    order = PyMem_Malloc((count + 1) * sizeof(Py_ssize_t));
    tmp = PyMem_Malloc((count + 1) * sizeof(Py_ssize_t));
    if (!order || !tmp) {
        PyErr_NoMemory();
        goto done;
    }
    for (size_t q = 0; q < count; q++)
        order[q] = (Py_ssize_t)q;
    merge_sort(order, tmp, (Py_ssize_t)count, ks);
    double reach = -INFINITY;
    for (size_t q = 0; q < count; q++) {
        Py_ssize_t o = order[q], t = tg[o];
        double floor_t = 4.0 * (double)t - half[t];
        double contrib = np_max(ke[o] - np_max(np_max(ks[o], reach), floor_t), 0.0);
        covered[t] += contrib;
        reach = np_max(reach, ke[o]);
    }
    double *occ = (double *)out.view.buf, *frac = occ + n;
    for (Py_ssize_t i = 0; i < n; i++) {
        int ok = valid[i] != 0.0;
        double width = ok ? 2.0 * half[i] : 1.0;
        double visible = np_max(width - covered[i], 0.0);
        int hidden = ok && visible <= tol;
        occ[i] = hidden ? 1.0 : 0.0;
        frac[i] = hidden ? 0.0 : np_min(visible / width, 1.0);
    }
    result = Py_None;
    Py_INCREF(result);
done:
    PyMem_Free(ks);
    PyMem_Free(ke);
    PyMem_Free(tg);
    PyMem_Free(covered);
    PyMem_Free(order);
    PyMem_Free(tmp);
    release((Buf *[]){&out, &bb}, got);
    return result;
}

/* ------------------------------------------------------------------------- dynamics
 * bicycle_step: oapp_sumo.core.dynamics.step_reference (the dynamic single-track model with
 * its low-speed kinematic blend, RK4 sub-steps), the same operations in the same order with
 * libm, as Python's math module computes them. */

/* The model's constants (dynamics._kernel_params). */
enum {
    D_M, D_IZ, D_LF, D_LR, D_CF, D_CR, D_V_HI, D_TAU_Y, D_TAU_R, D_SATURATED, D_FMAX_F,
    D_FMAX_R, D_SUBSTEP, D_COUNT
};

typedef struct {
    double delta, accel, m, iz, lf, lr, cf, cr, v_hi, v_lo, inv_band, inv_tau_y, inv_tau_r;
    double sin_d, cos_d, tan_d_over_l, fmax_f, fmax_r;
    int saturated;
} Model;

/* dynamics._make_deriv's deriv: (dx, dy, dpsi, dvx, dvy, dr) into k. */
static void deriv(const Model *M, double psi, double vx, double vy, double r, double *k)
{
    double c = cos(psi), s = sin(psi);
    k[0] = vx * c - vy * s;
    k[1] = vx * s + vy * c;
    k[2] = r;
    double w;
    if (vx >= M->v_hi)
        w = 1.0;
    else if (vx <= M->v_lo)
        w = 0.0;
    else {
        double u = (vx - M->v_lo) * M->inv_band;
        w = u * u * (3.0 - 2.0 * u);
    }
    double dvx_d, dvy_d, dr_d;
    if (w > 0.0) {
        double vxe = vx > M->v_lo ? vx : M->v_lo;
        double alpha_f = M->delta - atan((vy + M->lf * r) / vxe);
        double alpha_r = -atan((vy - M->lr * r) / vxe);
        double fyf, fyr;
        if (M->saturated) {
            fyf = M->fmax_f * tanh(M->cf * alpha_f / M->fmax_f);
            fyr = M->fmax_r * tanh(M->cr * alpha_r / M->fmax_r);
        } else {
            fyf = M->cf * alpha_f;
            fyr = M->cr * alpha_r;
        }
        dvx_d = M->accel + r * vy - fyf * M->sin_d / M->m;
        dvy_d = -r * vx + (fyf * M->cos_d + fyr) / M->m;
        dr_d = (M->lf * fyf * M->cos_d - M->lr * fyr) / M->iz;
        if (w == 1.0) {
            k[3] = dvx_d;
            k[4] = dvy_d;
            k[5] = dr_d;
            return;
        }
    } else {
        dvx_d = dvy_d = dr_d = 0.0;
    }
    double r_kin = vx * M->tan_d_over_l;
    double dvy_k = (M->lr * r_kin - vy) * M->inv_tau_y;
    double dr_k = (r_kin - r) * M->inv_tau_r;
    double kk = 1.0 - w;
    k[3] = w * dvx_d + kk * M->accel;
    k[4] = w * dvy_d + kk * dvy_k;
    k[5] = w * dr_d + kk * dr_k;
}

/* Python's float a % b (the result takes b's sign). */
static double py_mod(double a, double b)
{
    double mod = fmod(a, b);
    if (mod != 0.0) {
        if ((b < 0.0) != (mod < 0.0))
            mod += b;
    } else {
        mod = copysign(0.0, b);
    }
    return mod;
}

PyDoc_STRVAR(bicycle_step_doc,
"bicycle_step(x, y, psi, vx, vy, r, steer, accel, dt, params) -> (x, y, psi, vx, vy, r)\n\n"
"The state after dt [s] with the inputs held (dynamics.step_reference; params from\n"
"dynamics._kernel_params).");

static PyObject *bicycle_step(PyObject *Py_UNUSED(self), PyObject *args)
{
    double x, y, psi, vx, vy, r, delta, accel, dt;
    PyObject *o_p;
    if (!PyArg_ParseTuple(args, "dddddddddO", &x, &y, &psi, &vx, &vy, &r, &delta, &accel, &dt,
                          &o_p))
        return NULL;
    Buf bp;
    if (get_buf(o_p, &bp, "d", 8, 0, "params") < 0)
        return NULL;
    if (bp.n != D_COUNT) {
        PyBuffer_Release(&bp.view);
        PyErr_SetString(PyExc_ValueError, "bicycle_step: params of the wrong length");
        return NULL;
    }
    const double *p = (const double *)bp.view.buf;
    Model M;
    M.delta = delta;
    M.accel = accel;
    M.m = p[D_M];
    M.iz = p[D_IZ];
    M.lf = p[D_LF];
    M.lr = p[D_LR];
    M.cf = p[D_CF];
    M.cr = p[D_CR];
    double wheelbase = M.lf + M.lr;
    M.v_hi = p[D_V_HI];
    M.v_lo = 0.5 * M.v_hi;
    M.inv_band = 1.0 / (M.v_hi - M.v_lo);
    M.inv_tau_y = 1.0 / p[D_TAU_Y];
    M.inv_tau_r = 1.0 / p[D_TAU_R];
    M.sin_d = sin(delta);
    M.cos_d = cos(delta);
    M.tan_d_over_l = tan(delta) / wheelbase;
    M.saturated = p[D_SATURATED] != 0.0;
    M.fmax_f = p[D_FMAX_F];
    M.fmax_r = p[D_FMAX_R];
    double h_max = p[D_SUBSTEP];
    PyBuffer_Release(&bp.view);
    double remaining = dt;
    double eps = 1e-9 * h_max;
    double k1[6], k2[6], k3[6], k4[6];
    while (remaining > eps) {
        if (vx <= 0.0 && accel <= 0.0) {
            vx = vy = r = 0.0;
            break;
        }
        double h = remaining > h_max + eps ? h_max : remaining;
        int stops = 0;
        if (accel < 0.0 && vx + accel * h <= 0.0) {
            h = -vx / accel;
            stops = 1;
        }
        deriv(&M, psi, vx, vy, r, k1);
        double hh = 0.5 * h;
        deriv(&M, psi + hh * k1[2], vx + hh * k1[3], vy + hh * k1[4], r + hh * k1[5], k2);
        deriv(&M, psi + hh * k2[2], vx + hh * k2[3], vy + hh * k2[4], r + hh * k2[5], k3);
        deriv(&M, psi + h * k3[2], vx + h * k3[3], vy + h * k3[4], r + h * k3[5], k4);
        double h6 = h / 6.0;
        x += h6 * (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0]);
        y += h6 * (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1]);
        psi += h6 * (k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2]);
        vx += h6 * (k1[3] + 2.0 * (k2[3] + k3[3]) + k4[3]);
        vy += h6 * (k1[4] + 2.0 * (k2[4] + k3[4]) + k4[4]);
        r += h6 * (k1[5] + 2.0 * (k2[5] + k3[5]) + k4[5]);
        remaining -= h;
        if (stops || vx < 0.0)
            vx = vy = r = 0.0;
    }
    double pi = 3.141592653589793;
    psi = pi - py_mod(pi - psi, 2.0 * pi);
    if (psi <= -pi)
        psi += 2.0 * pi;
    return Py_BuildValue("(dddddd)", x, y, psi, vx, vy, r);
}

/* ------------------------------------------------------------------------------ RSS
 * rss_state: oapp_sumo.core.rss.rss_state for one ego (scalars) and N obstacles (arrays):
 * the side-aware safe distances (_side_aware with _lon and _lat), the gaps and the unsafe
 * flags, in the reference's order of operations. */

/* The RSS constants (rss._kernel_constants). */
enum {
    R_RHO, R_RHO_A, R_HALF_A_RHO2, R_TWO_BMIN, R_TWO_BMAX, R_RHO_ALAT, R_HALF_ALAT_RHO2,
    R_TWO_LAT_BMIN, R_MU, R_COUNT
};
/* Rows of the obstacles' table. */
enum { O_X, O_VX, O_Y, O_VY, O_LEN, O_WID, O_COUNT };

static inline double rss_lon(double v_rear, double v_front, const double *c)
{
    double v_rho = v_rear + c[R_RHO_A];
    double d = v_rear * c[R_RHO] + c[R_HALF_A_RHO2] + v_rho * v_rho / c[R_TWO_BMIN] -
               v_front * v_front / c[R_TWO_BMAX];
    return np_max(d, 0.0);
}

static inline double rss_g_lat(double u, const double *c)
{
    double u_rho = np_max(u + c[R_RHO_ALAT], 0.0);
    return u * c[R_RHO] + c[R_HALF_ALAT_RHO2] + u_rho * u_rho / c[R_TWO_LAT_BMIN];
}

static inline double rss_lat(double u1, double u2, const double *c)
{
    return c[R_MU] + np_max(rss_g_lat(u1, c) + rss_g_lat(u2, c), 0.0);
}

PyDoc_STRVAR(rss_state_doc,
"rss_state(out, obstacles, ex, evx, ey, evy, ego_length, ego_width, constants) -> bool\n\n"
"gap_x, gap_y, sigma_x, sigma_y, lon_unsafe, lat_unsafe, violation (1.0/0.0) into out\n"
"(7, n) from the obstacles' table (6, n): x, vx, y, vy, length, width. False (nothing\n"
"written) where an input is not finite or a speed or size is negative: the reference then\n"
"names it.");

static PyObject *rss_state_py(PyObject *Py_UNUSED(self), PyObject *args)
{
    PyObject *o_out, *o_ob, *o_c;
    double ex, evx, ey, evy, le, we;
    if (!PyArg_ParseTuple(args, "OOddddddO", &o_out, &o_ob, &ex, &evx, &ey, &evy, &le, &we,
                          &o_c))
        return NULL;
    Buf out, ob, cb;
    int got = 0;
    PyObject *result = NULL;
    if (get_buf(o_out, &out, "d", 8, 1, "out") < 0)
        goto done;
    got = 1;
    if (get_table(o_ob, &ob, O_COUNT, "obstacles") < 0)
        goto done;
    got = 2;
    if (get_buf(o_c, &cb, "d", 8, 0, "constants") < 0)
        goto done;
    got = 3;
    Py_ssize_t n = ob.n / O_COUNT;
    if (ob.n != O_COUNT * n || out.n != 7 * n || cb.n != R_COUNT) {
        PyErr_SetString(PyExc_ValueError, "rss_state: inconsistent array sizes");
        goto done;
    }
    const double *T = (const double *)ob.view.buf, *c = (const double *)cb.view.buf;
    const double *ox = T + O_X * n, *ovx = T + O_VX * n, *oy = T + O_Y * n;
    const double *ovy = T + O_VY * n, *lo = T + O_LEN * n, *wo = T + O_WID * n;
    int ok = isfinite(ex) && isfinite(evx) && evx >= 0.0 && isfinite(ey) && isfinite(evy) &&
             isfinite(le) && le >= 0.0 && isfinite(we) && we >= 0.0;
    for (Py_ssize_t i = 0; i < n && ok; i++)
        ok = isfinite(ox[i]) && isfinite(ovx[i]) && ovx[i] >= 0.0 && isfinite(oy[i]) &&
             isfinite(ovy[i]) && isfinite(lo[i]) && lo[i] >= 0.0 && isfinite(wo[i]) &&
             wo[i] >= 0.0;
    if (!ok) {
        result = Py_False;
        Py_INCREF(result);
        goto done;
    }
    double *o = (double *)out.view.buf;
    for (Py_ssize_t i = 0; i < n; i++) {
        int ahead = ox[i] >= ex;
        double v_rear = ahead ? evx : ovx[i], v_front = ahead ? ovx[i] : evx;
        double sigma_x = rss_lon(v_rear, v_front, c);
        double left = rss_lat(evy, -ovy[i], c), right = rss_lat(-evy, ovy[i], c);
        double dy = oy[i] - ey;
        double sigma_y = dy > 0 ? left : (dy < 0 ? right : np_max(left, right));
        double gap_x = np_max(fabs(ox[i] - ex) - 0.5 * (le + lo[i]), 0.0);
        double gap_y = np_max(fabs(oy[i] - ey) - 0.5 * (we + wo[i]), 0.0);
        int lon_unsafe = gap_x <= sigma_x, lat_unsafe = gap_y <= sigma_y;
        o[i] = gap_x;
        o[n + i] = gap_y;
        o[2 * n + i] = sigma_x;
        o[3 * n + i] = sigma_y;
        o[4 * n + i] = lon_unsafe ? 1.0 : 0.0;
        o[5 * n + i] = lat_unsafe ? 1.0 : 0.0;
        o[6 * n + i] = lon_unsafe && lat_unsafe ? 1.0 : 0.0;
    }
    result = Py_True;
    Py_INCREF(result);
done:
    release((Buf *[]){&out, &ob, &cb}, got);
    return result;
}

/* ------------------------------------------------------------------------- geometry
 * boxes_overlap: oapp_sumo.core.geometry.boxes_overlap_reference (the circumradius
 * pre-filter, then the separating-axis test on the four edge normals), with the cosines and
 * sines from numpy. */

PyDoc_STRVAR(boxes_overlap_doc,
"boxes_overlap(out, boxes_t, cos_b, sin_b, ax, ay, al, aw, ca, sa, margin) -> None\n\n"
"1.0 where box a overlaps boxes_t[:, i] (5, n) by more than margin [m], else 0.0, into\n"
"out (n,); cos_b, sin_b of the boxes' headings, ca, sa of a's (geometry.boxes_overlap).");

static PyObject *boxes_overlap(PyObject *Py_UNUSED(self), PyObject *args)
{
    PyObject *o_out, *o_b, *o_c, *o_s;
    double ax, ay, al, aw, ca, sa, margin;
    if (!PyArg_ParseTuple(args, "OOOOddddddd", &o_out, &o_b, &o_c, &o_s, &ax, &ay, &al, &aw,
                          &ca, &sa, &margin))
        return NULL;
    Buf out, bb, bc, bs;
    Buf *bufs[] = {&out, &bb, &bc, &bs};
    PyObject *objs[] = {o_out, o_b, o_c, o_s};
    const char *names[] = {"out", "boxes_t", "cos_b", "sin_b"};
    int got = 0;
    PyObject *result = NULL;
    for (; got < 4; got++) {
        int r = got == 1 ? get_table(objs[got], bufs[got], 5, names[got])
                         : get_buf(objs[got], bufs[got], "d", 8, got == 0, names[got]);
        if (r < 0)
            goto done;
    }
    Py_ssize_t n = out.n;
    if (bb.n != 5 * n || bc.n != n || bs.n != n) {
        PyErr_SetString(PyExc_ValueError, "boxes_overlap: inconsistent array sizes");
        goto done;
    }
    const double *B = (const double *)bb.view.buf;
    const double *bx = B, *by = B + n, *bl = B + 2 * n, *bw = B + 3 * n;
    const double *cbv = (const double *)bc.view.buf, *sbv = (const double *)bs.view.buf;
    double *o = (double *)out.view.buf;
    double ra_circ = hypot(al, aw);
    double widen = np_max(-margin, 0.0);
    double half_la = 0.5 * al, half_wa = 0.5 * aw;
    for (Py_ssize_t i = 0; i < n; i++) {
        double reach = 0.5 * (ra_circ + hypot(bl[i], bw[i])) * (1.0 + 1e-9) + 1e-9;
        reach = reach + widen;
        double dx = bx[i] - ax, dy = by[i] - ay;
        if (!(dx * dx + dy * dy <= reach * reach)) {
            o[i] = 0.0;
            continue;
        }
        double cb = cbv[i], sb = sbv[i];
        double half_lb = 0.5 * bl[i], half_wb = 0.5 * bw[i];
        double axes[4][2] = {{ca, sa}, {-sa, ca}, {cb, sb}, {-sb, cb}};
        int apart = 0;
        for (int k = 0; k < 4; k++) {
            double ux = axes[k][0], uy = axes[k][1];
            double ra = half_la * fabs(ux * ca + uy * sa) + half_wa * fabs(ux * -sa + uy * ca);
            double rb = half_lb * fabs(ux * cb + uy * sb) + half_wb * fabs(ux * -sb + uy * cb);
            apart |= !(fabs(ux * dx + uy * dy) < ra + rb - margin);
        }
        o[i] = apart ? 0.0 : 1.0;
    }
    result = Py_None;
    Py_INCREF(result);
done:
    release(bufs, got);
    return result;
}

/* ---------------------------------------------------------------- perception_labels */
PyDoc_STRVAR(perception_labels_doc,
"perception_labels(label, occ_since, safe_since, held, vis, emerge, in_range, occluded, frac,\n"
"    rows, prev_label, prev_occ, prev_safe, prev_held, safe, t, hidden_until_detected,\n"
"    min_occluded, clear_after, codes) -> int\n\n"
"One update of perception.Perception's labels (rules 1-6), _advance_reference bit for bit:\n"
"label (int8, n + 1), occ_since, safe_since (n + 1), held (bool, n + 1), vis (n) and emerge\n"
"(bool, n) are written; rows (intp, n) index the previous state arrays (m; -1 the last);\n"
"min_occluded and clear_after [s] already less the time tolerance; codes the labels\n"
"(VISIBLE, OCCLUDED, EMERGED, OUT_OF_RANGE, new). Returns how many emerged.");

static PyObject *perception_labels(PyObject *Py_UNUSED(self), PyObject *args)
{
    PyObject *o[15];
    double t, min_occ, clear_after;
    int hud, c_vis, c_occ, c_emg, c_out, c_new;
    if (!PyArg_ParseTuple(args, "OOOOOOOOOOOOOOOdidd(iiiii)", &o[0], &o[1], &o[2], &o[3],
                          &o[4], &o[5], &o[6], &o[7], &o[8], &o[9], &o[10], &o[11], &o[12],
                          &o[13], &o[14], &t, &hud, &min_occ, &clear_after, &c_vis, &c_occ,
                          &c_emg, &c_out, &c_new))
        return NULL;
    static const char *names[] = {"label", "occ_since", "safe_since", "held", "vis", "emerge",
                                  "in_range", "occluded", "frac", "rows", "prev_label",
                                  "prev_occ", "prev_safe", "prev_held", "safe"};
    static const char *fmts[] = {"b", "d", "d", "?", "d", "?", "?", "?", "d", "l", "b", "d",
                                 "d", "?", "?"};
    static const Py_ssize_t sizes[] = {1, 8, 8, 1, 8, 1, 1, 1, 8, sizeof(Py_ssize_t), 1, 8, 8,
                                       1, 1};
    Buf b[15];
    Buf *bufs[15];
    int got = 0;
    PyObject *result = NULL;
    if (get_bufs(o, b, bufs, 15, 6, names, fmts, sizes, &got) < 0)
        goto done;
    Py_ssize_t n = b[4].n, m = b[10].n;
    if (b[0].n != n + 1 || b[1].n != n + 1 || b[2].n != n + 1 || b[3].n != n + 1 ||
        b[5].n != n || b[6].n != n || b[7].n != n || b[8].n != n || b[9].n != n ||
        b[11].n != m || b[12].n != m || b[13].n != m || b[14].n != n) {
        PyErr_SetString(PyExc_ValueError, "perception_labels: inconsistent array sizes");
        goto done;
    }
    signed char *label = (signed char *)b[0].view.buf;
    double *occ_since = (double *)b[1].view.buf, *safe_since = (double *)b[2].view.buf;
    char *held = (char *)b[3].view.buf;
    double *vis = (double *)b[4].view.buf;
    char *emerge = (char *)b[5].view.buf;
    const char *in_range = (const char *)b[6].view.buf, *occluded = (const char *)b[7].view.buf;
    const double *frac = (const double *)b[8].view.buf;
    const Py_ssize_t *rows = (const Py_ssize_t *)b[9].view.buf;
    const signed char *prev_label = (const signed char *)b[10].view.buf;
    const double *prev_occ = (const double *)b[11].view.buf;
    const double *prev_safe = (const double *)b[12].view.buf;
    const char *prev_held = (const char *)b[13].view.buf, *safe = (const char *)b[14].view.buf;
    long emerged = 0;
    for (Py_ssize_t i = 0; i < n; i++) {
        Py_ssize_t r = rows[i] < 0 ? rows[i] + m : rows[i];
        if (r < 0 || r >= m) {
            PyErr_Format(PyExc_IndexError, "perception_labels: row %zd of %zd", rows[i], m);
            goto done;
        }
    }
    for (Py_ssize_t i = 0; i < n; i++) {
        Py_ssize_t r = rows[i] < 0 ? rows[i] + m : rows[i];
        int pl = prev_label[r];
        double po = prev_occ[r], ps = prev_safe[r];
        int ph = prev_held[r] != 0, inr = in_range[i] != 0, occ = occluded[i] != 0;
        int sf = safe[i] != 0;
        int was_occ = pl == c_occ, was_em = pl == c_emg;
        int hidden = inr && occ;
        if (hud)
            hidden = hidden || (!inr && (occ || was_occ));
        int shown = inr && !occ;
        int long_enough = t - po >= min_occ;
        int em = shown && was_occ && long_enough;
        int resume = shown && was_occ && !long_enough && ph;
        held[i] = hidden && (was_em || (was_occ && ph));
        int still_em = shown && was_em;
        double run = isnan(ps) ? t : ps;
        int starts = em || resume;
        double ss = ((still_em || starts) && sf) ? (still_em ? run : t) : QNAN;
        int cleared = still_em && sf && (t - ss >= clear_after);
        safe_since[i] = cleared ? QNAN : ss;
        occ_since[i] = hidden ? (was_occ ? po : t) : QNAN;
        int lab = c_vis;
        if (hidden)
            lab = c_occ;
        if (starts || (still_em && !cleared))
            lab = c_emg;
        if (!inr && !hidden)
            lab = c_out;
        label[i] = (signed char)lab;
        vis[i] = shown ? frac[i] : 0.0;
        emerge[i] = (char)em;
        emerged += em;
    }
    label[n] = (signed char)c_new;
    occ_since[n] = QNAN;
    safe_since[n] = QNAN;
    held[n] = 0;
    result = PyLong_FromLong(emerged);
done:
    release(bufs, got);
    return result;
}

/* ---------------------------------------------------------------- road_rows */
PyDoc_STRVAR(road_rows_doc,
"road_rows(s_out, vals, ints, dist, same, s, floats, ints_t, blend, end_s, s_max, ds) -> bool\n\n"
"The cross-section of route_road.RouteRoad at the positions s (n,) [m], bit for bit its\n"
"numpy code: s_out the clamped s, vals (n, F) the float columns (interpolated where blend\n"
"of the cell, the nearest grid row elsewhere), ints (n, I) int64 and dist (n, K) [m] of the\n"
"nearest grid row (end_s - s); same (n,) bool: row r holds the lanes of row r - 1 (centres,\n"
"widths, permissions, speed limit: columns 0..2K-1 and 2K+2 of vals, K..2K-1 of ints; NaN\n"
"equal to NaN). Writes nothing and returns False if an s is not finite.");

static PyObject *road_rows(PyObject *Py_UNUSED(self), PyObject *args)
{
    PyObject *o[10];
    double s_max, ds;
    if (!PyArg_ParseTuple(args, "OOOOOOOOOOdd", &o[0], &o[1], &o[2], &o[3], &o[4], &o[5],
                          &o[6], &o[7], &o[8], &o[9], &s_max, &ds))
        return NULL;
    static const char *names[] = {"s_out", "vals", "ints", "dist", "same", "s", "floats",
                                  "ints_t", "blend", "end_s"};
    static const char *fmts[] = {"d", "d", "l", "d", "?", "d", "d", "l", "?", "d"};
    static const Py_ssize_t sizes[] = {8, 8, 8, 8, 1, 8, 8, 8, 1, 8};
    Buf b[10];
    Buf *bufs[10];
    int got = 0;
    PyObject *result = NULL;
    if (get_bufs(o, b, bufs, 10, 5, names, fmts, sizes, &got) < 0)
        goto done;
    Py_ssize_t n = b[5].n, G = b[8].n;
    Py_ssize_t F = G ? b[6].n / G : 0, I = G ? b[7].n / G : 0, K = G ? b[9].n / G : 0;
    if (G < 2 || K < 1 || F * G != b[6].n || I * G != b[7].n || K * G != b[9].n ||
        F < 3 * K + 2 || I < 2 * K || b[0].n != n || b[1].n != n * F || b[2].n != n * I ||
        b[3].n != n * K || b[4].n != n) {
        PyErr_SetString(PyExc_ValueError, "road_rows: inconsistent array sizes");
        goto done;
    }
    if (!(ds > 0.0) || !isfinite(ds) || !(s_max >= 0.0) || !isfinite(s_max)) {
        PyErr_SetString(PyExc_ValueError, "road_rows: ds must be > 0 and s_max >= 0, finite");
        goto done;
    }
    const double *s = (const double *)b[5].view.buf;
    for (Py_ssize_t r = 0; r < n; r++) {
        if (!isfinite(s[r])) {
            result = Py_False;
            Py_INCREF(result);
            goto done;
        }
    }
    double *s_out = (double *)b[0].view.buf, *vals = (double *)b[1].view.buf;
    long long *ints = (long long *)b[2].view.buf;
    double *dist = (double *)b[3].view.buf;
    char *same = (char *)b[4].view.buf;
    const double *floats = (const double *)b[6].view.buf, *end_s = (const double *)b[9].view.buf;
    const long long *ints_t = (const long long *)b[7].view.buf;
    const char *blend = (const char *)b[8].view.buf;
    for (Py_ssize_t r = 0; r < n; r++) {
        double sc = s[r] < 0.0 ? 0.0 : s[r]; /* np.clip(s, 0, s_max): -0.0 stays */
        sc = sc > s_max ? s_max : sc;
        double u = sc / ds;
        Py_ssize_t i0 = u < (double)(G - 2) ? (Py_ssize_t)u : G - 2; /* no cast out of range */
        double f = u - (double)i0;
        Py_ssize_t near = f < 0.5 ? i0 : i0 + 1;
        s_out[r] = sc;
        const double *a = floats + i0 * F, *bb = a + F, *nr = floats + near * F;
        double *v = vals + r * F;
        if (blend[i0]) {
            for (Py_ssize_t c = 0; c < F; c++)
                v[c] = a[c] + f * (bb[c] - a[c]);
        } else {
            for (Py_ssize_t c = 0; c < F; c++)
                v[c] = nr[c];
        }
        memcpy(ints + r * I, ints_t + near * I, (size_t)I * sizeof(long long));
        for (Py_ssize_t j = 0; j < K; j++)
            dist[r * K + j] = end_s[near * K + j] - sc;
        if (r == 0) {
            same[0] = 0;
            continue;
        }
        const double *pv = v - F;
        const long long *pi = ints + (r - 1) * I, *ci = ints + r * I;
        int eq = 1;
        for (Py_ssize_t c = 0; c < 2 * K && eq; c++)
            eq = v[c] == pv[c] || (isnan(v[c]) && isnan(pv[c]));
        for (Py_ssize_t j = K; j < 2 * K && eq; j++)
            eq = (ci[j] != 0) == (pi[j] != 0);
        Py_ssize_t sp = 2 * K + 2;
        eq = eq && (v[sp] == pv[sp] || (isnan(v[sp]) && isnan(pv[sp])));
        same[r] = (char)eq;
    }
    result = Py_True;
    Py_INCREF(result);
done:
    release(bufs, got);
    return result;
}

/* ---------------------------------------------------------------- speed_ahead */
/* np.interp(x, xp, fp) of one x (numpy's arr_interp, fp[0] and fp[-1] beyond the ends):
 * j the last point with xp[j] <= x (xp sorted, no NaN). */
static double np_interp(double x, const double *xp, const double *fp, Py_ssize_t m)
{
    if (m == 1)
        return fp[0]; /* numpy compares only: a NaN x too */
    if (isnan(x))
        return x;
    if (x < xp[0])
        return fp[0];
    if (x > xp[m - 1])
        return fp[m - 1];
    Py_ssize_t lo = 0, hi = m; /* the first point above x, by bisection */
    while (lo < hi) {
        Py_ssize_t mid = lo + ((hi - lo) >> 1);
        if (x >= xp[mid])
            lo = mid + 1;
        else
            hi = mid;
    }
    Py_ssize_t j = lo - 1;
    if (j == m - 1 || xp[j] == x)
        return fp[j];
    double slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j]);
    double r = slope * (x - xp[j]) + fp[j];
    if (isnan(r)) {
        r = slope * (x - xp[j + 1]) + fp[j + 1];
        if (isnan(r) && fp[j] == fp[j + 1])
            r = fp[j];
    }
    return r;
}

PyDoc_STRVAR(speed_ahead_doc,
"speed_ahead(s, limit, xp, fp, length, lat_accel, decel, s0) -> float\n\n"
"route_road.speed_ahead_mps after its speed limits: min over the points s (n,) [m] of\n"
"sqrt(allowed^2 + 2 decel (s - s0)), allowed the smaller of limit (n,) [m/s] and the curve\n"
"speed sqrt(lat_accel / max(|kappa|, 1e-9)), kappa = np.interp(clip(s, 0, length), xp, fp)\n"
"(the reference line's curvature at its vertices).");

static PyObject *speed_ahead(PyObject *Py_UNUSED(self), PyObject *args)
{
    PyObject *o[4];
    double length, lat_accel, decel, s0;
    if (!PyArg_ParseTuple(args, "OOOOdddd", &o[0], &o[1], &o[2], &o[3], &length, &lat_accel,
                          &decel, &s0))
        return NULL;
    static const char *names[] = {"s", "limit", "xp", "fp"};
    Buf b[4];
    Buf *bufs[4];
    int got = 0;
    PyObject *result = NULL;
    if (get_bufs(o, b, bufs, 4, 0, names, NULL, NULL, &got) < 0)
        goto done;
    Py_ssize_t n = b[0].n, m = b[2].n;
    if (n < 1 || b[1].n != n || m < 1 || b[3].n != m) {
        PyErr_SetString(PyExc_ValueError, "speed_ahead: inconsistent array sizes");
        goto done;
    }
    const double *sv = (const double *)b[0].view.buf, *limit = (const double *)b[1].view.buf;
    const double *xp = (const double *)b[2].view.buf, *fp = (const double *)b[3].view.buf;
    double two_b = 2.0 * decel, best = 0.0;
    for (Py_ssize_t i = 0; i < n; i++) {
        double sc = sv[i] < 0.0 ? 0.0 : sv[i]; /* np.clip(s, 0, length) */
        sc = sc > length ? length : sc;
        double kappa = fabs(np_interp(sc, xp, fp, m));
        /* np.maximum and np.minimum: NaN wins */
        double curve = sqrt(lat_accel / (isnan(kappa) || kappa > 1e-9 ? kappa : 1e-9));
        double allowed = isnan(limit[i]) || limit[i] < curve ? limit[i] : curve;
        double v = sqrt(allowed * allowed + two_b * (sv[i] - s0));
        if (i == 0 || isnan(v) || v < best)
            best = v;
        if (isnan(v))
            break;
    }
    result = PyFloat_FromDouble(best);
done:
    release(bufs, got);
    return result;
}

/* ---------------------------------------------------------------- path_projection */
PyDoc_STRVAR(path_projection_doc,
"path_projection(xy, yaw, px, py, preview) -> tuple | None\n\n"
"The projection of control.TrackingController.command, bit for bit: the point (px, py) [m]\n"
"onto the polyline xy (m, 2) (its first and last segments extended), and the segment a\n"
"preview distance [m] ahead. Returns (i, t, seg_len, sx, sy, rx, ry, j, len_j): segment i,\n"
"the point's parameter t on it, its length [m], its vector (sx, sy) and the offset (rx, ry)\n"
"[m] of the point from its nearest point; j the segment ahead (-1: none), len_j its length\n"
"[m]. None when a value is not finite or two consecutive points coincide.");

static PyObject *path_projection(PyObject *Py_UNUSED(self), PyObject *args)
{
    PyObject *o[2];
    double px, py, preview;
    if (!PyArg_ParseTuple(args, "OOddd", &o[0], &o[1], &px, &py, &preview))
        return NULL;
    static const char *names[] = {"xy", "yaw"};
    Buf b[2];
    Buf *bufs[2];
    int got = 0;
    PyObject *result = NULL;
    double *work = NULL;
    if (get_bufs(o, b, bufs, 2, 0, names, NULL, NULL, &got) < 0)
        goto done;
    const Buf bxy = b[0], byaw = b[1];
    Py_ssize_t m = byaw.n, ns = m - 1;
    if (m < 2 || bxy.n != 2 * m) {
        PyErr_SetString(PyExc_ValueError, "path_projection: inconsistent array sizes");
        goto done;
    }
    const double *xy = (const double *)bxy.view.buf, *yaw = (const double *)byaw.view.buf;
    work = PyMem_Malloc((size_t)(2 * ns) * sizeof(double));
    if (work == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    double *len2 = work, *lens = work + ns;
    double len2_min = 0.0; /* np.min: NaN wins */
    for (Py_ssize_t k = 0; k < ns; k++) {
        double sx = xy[2 * k + 2] - xy[2 * k], sy = xy[2 * k + 3] - xy[2 * k + 1];
        len2[k] = sx * sx + sy * sy;
        if (k == 0 || (!isnan(len2_min) && (isnan(len2[k]) || len2[k] < len2_min)))
            len2_min = len2[k];
    }
    double total = numpy_sum(len2, ns) + numpy_sum(yaw, m);
    if (!isfinite(total) || !(len2_min > 0.0)) {
        result = Py_None;
        Py_INCREF(result);
        goto done;
    }
    Py_ssize_t best = 0;
    double best_d2 = 0.0, best_t = 0.0, best_rx = 0.0, best_ry = 0.0;
    for (Py_ssize_t k = 0; k < ns; k++) {
        double sx = xy[2 * k + 2] - xy[2 * k], sy = xy[2 * k + 3] - xy[2 * k + 1];
        double wx = px - xy[2 * k], wy = py - xy[2 * k + 1];
        double t = (wx * sx + wy * sy) / len2[k];
        double tc = isnan(t) ? t : npx_min(npx_max(t, 0.0), 1.0); /* np.minimum(np.maximum) */
        if (k == 0)
            tc = ns > 1 ? py_min(t, 1.0) : t;
        if (k == ns - 1 && ns > 1)
            tc = py_max(t, 0.0);
        double rx = wx - tc * sx, ry = wy - tc * sy;
        double d2 = rx * rx + ry * ry;
        if (k == 0 || (!isnan(best_d2) && (isnan(d2) || d2 < best_d2))) {
            best = k;
            best_d2 = d2;
            best_t = tc;
            best_rx = rx;
            best_ry = ry;
        }
    }
    Py_ssize_t i = best;
    double seg_len = sqrt(len2[i]);
    double remaining = preview - (1.0 - best_t) * seg_len;
    Py_ssize_t j = -1;
    double len_j = 0.0;
    if (remaining > 0.0 && i + 1 < ns) {
        Py_ssize_t n_ahead = ns - (i + 1), k = 0;
        double run = 0.0;
        for (Py_ssize_t q = 0; q < n_ahead; q++)
            lens[q] = sqrt(len2[i + 1 + q]);
        /* np.searchsorted(np.cumsum(lengths), remaining): the first running sum >= it */
        for (k = 0; k < n_ahead; k++) {
            run = k == 0 ? lens[0] : run + lens[k];
            if (!(run < remaining))
                break;
        }
        if (k > n_ahead - 1)
            k = n_ahead - 1;
        j = i + 1 + k;
        len_j = lens[k];
    }
    double sxi = xy[2 * i + 2] - xy[2 * i], syi = xy[2 * i + 3] - xy[2 * i + 1];
    result = Py_BuildValue("(nddddddnd)", i, best_t, seg_len, sxi, syi, best_rx, best_ry, j,
                           len_j);
done:
    PyMem_Free(work);
    release(bufs, got);
    return result;
}

/* ---------------------------------------------------------------- to_world */
PyDoc_STRVAR(to_world_doc,
"to_world(out, s, d, s_vtx, seg_len, nrm0, dnrm, pts, seg, length) -> None\n\n"
"frames.Centerline.to_world of arrays up to its numpy arctan2, bit for bit: out (4, n) the\n"
"world x, y [m] of the road-frame points (s, d) (n,) [m] and the arguments -nx, ny of the\n"
"heading's arctan2 (the unit normal at s); the line's tables as Centerline holds them.");

static PyObject *to_world(PyObject *Py_UNUSED(self), PyObject *args)
{
    PyObject *o[9];
    double length;
    if (!PyArg_ParseTuple(args, "OOOOOOOOOd", &o[0], &o[1], &o[2], &o[3], &o[4], &o[5], &o[6],
                          &o[7], &o[8], &length))
        return NULL;
    static const char *names[] = {"out", "s", "d", "s_vtx", "seg_len", "nrm0", "dnrm", "pts",
                                  "seg"};
    Buf b[9];
    Buf *bufs[9];
    int got = 0;
    PyObject *result = NULL;
    if (get_bufs(o, b, bufs, 9, 1, names, NULL, NULL, &got) < 0)
        goto done;
    Py_ssize_t n = b[1].n, ns = b[4].n;
    if (ns < 1 || b[0].n != 4 * n || b[2].n != n || b[3].n != ns + 1 || b[5].n != 2 * ns ||
        b[6].n != 2 * ns || b[7].n != 2 * (ns + 1) || b[8].n != 2 * ns) {
        PyErr_SetString(PyExc_ValueError, "to_world: inconsistent array sizes");
        goto done;
    }
    double *out = (double *)b[0].view.buf;
    const double *sv = (const double *)b[1].view.buf, *dv = (const double *)b[2].view.buf;
    const double *s_vtx = (const double *)b[3].view.buf, *seg_len = (const double *)b[4].view.buf;
    const double *nrm0 = (const double *)b[5].view.buf, *dnrm = (const double *)b[6].view.buf;
    const double *pts = (const double *)b[7].view.buf, *seg = (const double *)b[8].view.buf;
    Py_ssize_t nv = ns + 1;
    for (Py_ssize_t r = 0; r < n; r++) {
        double s = sv[r], d = dv[r];
        /* np.searchsorted(s_vtx, s, side="right"): how many vertices lie at or before s
         * (numpy sorts a NaN last, here it finds segment 0: either way all is NaN) */
        Py_ssize_t lo = 0, hi = nv;
        while (lo < hi) {
            Py_ssize_t mid = lo + ((hi - lo) >> 1);
            if (s_vtx[mid] <= s)
                lo = mid + 1;
            else
                hi = mid;
        }
        Py_ssize_t i = lo - 1;
        i = i < 0 ? 0 : (i > ns - 1 ? ns - 1 : i);
        int before = s < 0.0, after = s > length;
        double t = before ? 0.0 : (after ? 1.0 : (s - s_vtx[i]) / seg_len[i]);
        double ext = before ? s : (after ? s - length : 0.0);
        double nx = nrm0[2 * i] + t * dnrm[2 * i];
        double ny = nrm0[2 * i + 1] + t * dnrm[2 * i + 1];
        double nlen = hypot(nx, ny);
        nx = nx / nlen;
        ny = ny / nlen;
        double bx = pts[2 * i] + t * seg[2 * i] + ext * ny;
        double by = pts[2 * i + 1] + t * seg[2 * i + 1] - ext * nx;
        out[r] = bx + d * nx;
        out[n + r] = by + d * ny;
        out[2 * n + r] = -nx;
        out[3 * n + r] = ny;
    }
    result = Py_None;
    Py_INCREF(result);
done:
    release(bufs, got);
    return result;
}

PyDoc_STRVAR(numpy_interp_doc,
"numpy_interp(x, xp, fp) -> float\n\nfloat(np.interp(x, xp, fp)) of a float x and float64 tables, as\n"
"speed_ahead computes it (for tests).");

static PyObject *numpy_interp_py(PyObject *Py_UNUSED(self), PyObject *args)
{
    PyObject *o_xp, *o_fp;
    double x;
    if (!PyArg_ParseTuple(args, "dOO", &x, &o_xp, &o_fp))
        return NULL;
    Buf xp, fp;
    if (get_buf(o_xp, &xp, "d", 8, 0, "xp") < 0)
        return NULL;
    if (get_buf(o_fp, &fp, "d", 8, 0, "fp") < 0) {
        PyBuffer_Release(&xp.view);
        return NULL;
    }
    PyObject *r = NULL;
    if (xp.n < 1 || fp.n != xp.n)
        PyErr_SetString(PyExc_ValueError, "numpy_interp: inconsistent array sizes");
    else
        r = PyFloat_FromDouble(np_interp(x, (const double *)xp.view.buf,
                                         (const double *)fp.view.buf, xp.n));
    PyBuffer_Release(&xp.view);
    PyBuffer_Release(&fp.view);
    return r;
}

PyDoc_STRVAR(pairwise_doc,
"numpy_sum(a) -> float\n\nfloat(np.sum(a)) of a float64 array, by numpy's pairwise summation "
"(for tests).");

static PyObject *numpy_sum_py(PyObject *Py_UNUSED(self), PyObject *arg)
{
    Buf a;
    if (get_buf(arg, &a, "d", 8, 0, "a") < 0)
        return NULL;
    double r = numpy_sum((const double *)a.view.buf, a.n);
    PyBuffer_Release(&a.view);
    return PyFloat_FromDouble(r);
}

static PyMethodDef methods[] = {
    {"follow", follow, METH_VARARGS, follow_doc},
    {"frenet", frenet, METH_VARARGS, frenet_doc},
    {"boxes_overlap", boxes_overlap, METH_VARARGS, boxes_overlap_doc},
    {"rss_state", rss_state_py, METH_VARARGS, rss_state_doc},
    {"bicycle_step", bicycle_step, METH_VARARGS, bicycle_step_doc},
    {"occlusion_union", occlusion_union, METH_VARARGS, occlusion_union_doc},
    {"occlusion_rays", occlusion_rays, METH_VARARGS, occlusion_rays_doc},
    {"occlusion_intervals", occlusion_intervals, METH_VARARGS, occlusion_intervals_doc},
    {"perception_labels", perception_labels, METH_VARARGS, perception_labels_doc},
    {"road_rows", road_rows, METH_VARARGS, road_rows_doc},
    {"speed_ahead", speed_ahead, METH_VARARGS, speed_ahead_doc},
    {"path_projection", path_projection, METH_VARARGS, path_projection_doc},
    {"to_world", to_world, METH_VARARGS, to_world_doc},
    {"numpy_sum", numpy_sum_py, METH_O, pairwise_doc},
    {"numpy_interp", numpy_interp_py, METH_VARARGS, numpy_interp_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_kernels",
    "Compiled kernels of oapp_sumo.core, bit for bit the Python reference implementations.",
    -1, methods,
};

/* The interface's version: oapp_sumo/core/kernels.py loads a module of its own ABI only
 * (raise both when an argument list or table layout changes). */
#define KERNELS_ABI 3

PyMODINIT_FUNC PyInit__kernels(void)
{
    PyObject *m = PyModule_Create(&module);
    if (m != NULL && PyModule_AddIntConstant(m, "ABI", KERNELS_ABI) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
