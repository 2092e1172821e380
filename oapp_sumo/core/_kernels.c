/* Compiled kernels of the pure-maths layer: no SUMO, no numpy C API (buffers only).
 *
 * follow: the local path of PF planners, the recurrence of
 * oapp_sumo.core.potential.PathField.follow_reference (paper Eq. 6 at each path point, with
 * Eqs. 2-4 of the road and the obstacles), bit for bit: the same operations in the same
 * order in IEEE double precision, libm where the reference calls Python's math module, and
 * numpy's own exp (called back, passed in) where the reference calls numpy's. Built with
 * -ffp-contract=off so that no multiply-add is fused.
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
    if (b->view.itemsize != itemsize || strcmp(f, fmt) != 0) {
        PyErr_Format(PyExc_TypeError, "%s: a contiguous buffer of '%s' (%zd bytes) expected, got "
                     "'%s' (%zd bytes)", name, fmt, itemsize, b->view.format, b->view.itemsize);
        PyBuffer_Release(&b->view);
        return -1;
    }
    b->n = b->view.len / itemsize;
    return 0;
}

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
                         const double *start, Py_ssize_t k, const double *near, Py_ssize_t kk,
                         Py_ssize_t n_obst, const double *p, PyObject *np_exp, double *fox,
                         double *foy, double *out)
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
        const double *ox = near, *oy = near + kk, *ax = near + 2 * kk, *ay = near + 3 * kk;
        const double *wx = near + 4 * kk, *wy = near + 5 * kk, *jj = near + 6 * kk;
        double eps = p[P_EPS], k_exp = p[P_K_EXP], scale = p[P_SCALE];
        int count = 0;
        double t0x = 0.0, t0y = 0.0, t1x = 0.0, t1y = 0.0;
        Py_ssize_t first_j = -1;
        for (Py_ssize_t i = (Py_ssize_t)start[k]; i < (Py_ssize_t)start[k + 1]; i++) {
            double dx = x - ox[i];
            double dy = y - oy[i];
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
            Py_ssize_t j = (Py_ssize_t)jj[i];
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
            for (Py_ssize_t i = (Py_ssize_t)start[k]; i < (Py_ssize_t)start[k + 1]; i++) {
                Py_ssize_t j = (Py_ssize_t)jj[i];
                fox[j] = 0.0;
                foy[j] = 0.0;
            }
        fx = p[P_FA] + sx;
        fy = f_edge + f_div + f_route + sy;
    }
    double theta = atan2(fy, py_max(fx, p[P_FX_FLOOR]));
    *out = py_min(py_max(theta, -p[P_HEADING_MAX]), p[P_HEADING_MAX]);
    return 0;
}

PyDoc_STRVAR(follow_doc,
"follow(out, start, near, n_obst, params, sec_x, sec, marks, np_exp, x, y, heading, step_m,\n"
"       turn_max, lo, hi) -> None\n\n"
"The local path's points into out (3, n) float64: x [m], y [m], heading [rad] (see\n"
"PathField.follow_reference; the arrays are packed by PathField.follow).");

static PyObject *follow(PyObject *Py_UNUSED(self), PyObject *args)
{
    PyObject *o_out, *o_start, *o_near, *o_params, *o_sec_x, *o_sec, *o_marks, *np_exp;
    Py_ssize_t n_obst;
    double x, y, heading, step_m, turn_max, lo, hi;
    if (!PyArg_ParseTuple(args, "OOOnOOOOOddddddd", &o_out, &o_start, &o_near, &n_obst,
                          &o_params, &o_sec_x, &o_sec, &o_marks, &np_exp, &x, &y, &heading,
                          &step_m, &turn_max, &lo, &hi))
        return NULL;
    Buf out, start, near, params, sec_x, sec, marks;
    int got = 0;
    PyObject *result = NULL;
    double *fox = NULL;
    if (get_buf(o_out, &out, "d", 8, 1, "out") < 0)
        goto done;
    got = 1;
    if (get_buf(o_start, &start, "d", 8, 0, "start") < 0)
        goto done;
    got = 2;
    if (get_buf(o_near, &near, "d", 8, 0, "near") < 0)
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
    Py_ssize_t kk = near.n / 7;
    Py_ssize_t m = sec_x.n;
    if (out.n != 3 * n || start.n != n + 1 || near.n != 7 * kk || params.n != P_COUNT ||
        m < 1 || sec.n != S_COUNT * m || n_obst < 0) {
        PyErr_SetString(PyExc_ValueError, "follow: inconsistent array sizes");
        goto done;
    }
    const double *st = (const double *)start.view.buf;
    for (Py_ssize_t k = 0; k <= n; k++)
        if (!(st[k] >= 0.0 && st[k] <= (double)kk && (k == 0 || st[k] >= st[k - 1]))) {
            PyErr_SetString(PyExc_ValueError, "follow: start must rise within near");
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
    const double *nr = (const double *)near.view.buf;
    for (Py_ssize_t i = 0; i < kk; i++) {
        double j = nr[6 * kk + i];
        if (!(j >= 0.0 && j < (double)n_obst)) {
            PyErr_SetString(PyExc_ValueError, "follow: obstacle index out of range");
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
            while (i < m && sx[i] <= x)
                i++;
            i = i > 0 ? i - 1 : 0;
            double field;
            if (field_heading(x, y, sc + i * S_COUNT, (const double *)marks.view.buf, st, k, nr,
                              kk, n_obst, p, np_exp, fox, fox ? fox + n_obst : NULL,
                              &field) < 0)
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
    Buf *bufs[] = {&out, &start, &near, &params, &sec_x, &sec, &marks};
    for (int i = 0; i < got; i++)
        PyBuffer_Release(&bufs[i]->view);
    return result;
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
    {"numpy_sum", numpy_sum_py, METH_O, pairwise_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_kernels",
    "Compiled kernels of oapp_sumo.core, bit for bit the Python reference implementations.",
    -1, methods,
};

PyMODINIT_FUNC PyInit__kernels(void) { return PyModule_Create(&module); }
