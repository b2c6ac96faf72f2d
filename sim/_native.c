/* The feasibility check's inner loop (sim/feasibility.py), compiled: one pass per candidate.

   Why: the numpy check costs about 0.4 ms a call whatever its size (a hundred small array
   operations) and cannot stop at a candidate's first collision; the planner calls it a few
   times a plan. This file does the same arithmetic, in the same order, candidate by candidate:
   the table, the support under the footprint centre, the reachability map, then the collision
   margin (enclosing box, the target's core, then each yaw with Bullet's rounded prisms, as
   sim/clearance.py). Pairs that numpy would hand to pybullet (an object that is not upright, a
   distance within BAND of the margin) are returned to Python, which asks pybullet. So the
   verdicts are those of the numpy path (tests/sim/test_native.py).

   Built by setup.py without -ffast-math and with -ffp-contract=off, so no multiply-add is fused
   and every double is the one numpy computes. One caveat: on a CPU with AVX-512, numpy may take
   arctan2 from its own vector library rather than the C library's atan2 used here; the two can
   differ in the last bit, which matters only for an azimuth within ~1e-16 rad of the reach
   map's limits. */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>

enum { OK = 0, COLLISION = 1, OFF_TABLE = 2, UNREACHABLE = 3, UNSTABLE = 4 };

/* scalars */
enum {
    S_HALF_X, S_HALF_Y, S_EXT_X, S_EXT_Y, S_EXT_Z, S_EPS, S_STACK, S_REFERENCE, S_MARGIN, S_BAND,
    S_SKIP, S_REACH_X, S_REACH_Y, S_REACH_Z, S_COUNT
};
/* top faces, one row each (sim.geometry.Supports) */
enum { F_KIND, F_INDEX, F_TOP, F_CX, F_CY, F_HX, F_HY, F_RADIUS2, F_R00, F_R01, F_R10, F_R11, F_LOX, F_LOY, F_HIX, F_HIY, F_COUNT };
enum { FACE_BOX = 0, FACE_ROUND = 1, FACE_AABB = 2 };
/* the reachability map (sim.arm.ReachMap) and the grasp */
enum {
    R_BX, R_BY, R_BZ, R_R0, R_DR, R_RLAST, R_Z0, R_DZ, R_ZLAST, R_AZLO, R_AZHI, R_BASEYAW, R_DEPTH, R_APPROACH,
    R_NR, R_NZ, R_COUNT
};
/* a prism (sim.clearance.Prisms), its fields in that order */
enum { P_X, P_Y, P_COS, P_SIN, P_HX, P_HY, P_ROUND, P_Z, P_HZ, P_GROW, P_COUNT };
/* another object: its AABB, whether clearance models it, its prism */
enum { O_LO = 0, O_HI = 3, O_MODELLED = 6, O_PRISM = 7, O_COUNT = 7 + P_COUNT };

/* np.maximum and np.minimum on finite values: sim/feasibility.py packs only scenes whose numbers
   are all finite (a NaN would be dropped here where numpy keeps it), and a candidate reaches
   these only once it is on the table. */
static double maxd(double a, double b) { return a > b ? a : b; }
static double mind(double a, double b) { return a < b ? a : b; }

static double to_rect(double px, double py, double hx, double hy) {
    return hypot(maxd(fabs(px) - hx, 0.0), maxd(fabs(py) - hy, 0.0));
}

static double rect_rect(double dx, double dy, double c, double s, double ax, double ay, double bx, double by,
                        double cutoff) {
    double ac = fabs(c), as = fabs(s);
    double ux = c * dx + s * dy, uy = c * dy - s * dx;
    double apart = maxd(maxd(fabs(dx) - ax - bx * ac - by * as, fabs(dy) - ay - bx * as - by * ac),
                        maxd(fabs(ux) - bx - ax * ac - ay * as, fabs(uy) - by - ax * as - ay * ac));
    if (!(apart > 0.0 && apart <= cutoff)) return maxd(apart, 0.0);
    double best = INFINITY;
    static const double SX[4] = {1.0, 1.0, -1.0, -1.0}, SY[4] = {1.0, -1.0, 1.0, -1.0};
    for (int i = 0; i < 4; i++) {
        double sx = SX[i], sy = SY[i];
        double px = dx + sx * bx * c - sy * by * s, py = dy + sx * bx * s + sy * by * c;
        double qx = -ux + sx * ax * c + sy * ay * s, qy = -uy - sx * ax * s + sy * ay * c;
        best = mind(best, mind(to_rect(px, py, ax, ay), to_rect(qx, qy, bx, by)));
    }
    return best;
}

/* sim.clearance.distance for one pair: prism a moved to (x, y, z), prism b where it is. */
static double distance(const double *a, double x, double y, double z, const double *b, double cutoff) {
    double ex = b[P_X] - x, ey = b[P_Y] - y;
    double dx = a[P_COS] * ex + a[P_SIN] * ey, dy = a[P_COS] * ey - a[P_SIN] * ex;
    int ar = a[P_ROUND] != 0.0, br = b[P_ROUND] != 0.0;
    double gap_z = maxd(0.0, fabs(z - b[P_Z]) - a[P_HZ] - b[P_HZ]);
    double flat;
    if (ar && br) {
        flat = maxd(0.0, hypot(dx, dy) - a[P_HX] - b[P_HX]);
    } else if (br) {
        flat = maxd(0.0, to_rect(dx, dy, a[P_HX], a[P_HY]) - b[P_HX]);
    } else if (ar) {
        double bx = b[P_COS] * -ex + b[P_SIN] * -ey, by = b[P_COS] * -ey - b[P_SIN] * -ex;
        flat = maxd(0.0, to_rect(bx, by, b[P_HX], b[P_HY]) - a[P_HX]);
    } else {
        double c = a[P_COS] * b[P_COS] + a[P_SIN] * b[P_SIN];
        double s = a[P_COS] * b[P_SIN] - a[P_SIN] * b[P_COS];
        double reach = cutoff + a[P_GROW] + b[P_GROW];
        double flat_cutoff = sqrt(maxd(reach * reach - gap_z * gap_z, 0.0));
        flat = rect_rect(dx, dy, c, s, a[P_HX], a[P_HY], b[P_HX], b[P_HY], flat_cutoff);
    }
    return hypot(flat, gap_z) - a[P_GROW] - b[P_GROW];
}

static double remainder_py(double a, double b) { /* numpy's np.remainder (Python's %) */
    double mod = fmod(a, b);
    if (mod != 0.0) {
        if ((b < 0) != (mod < 0)) mod += b;
    } else {
        mod = copysign(0.0, b);
    }
    return mod;
}

static int reachable(const double *R, const unsigned char *ok, double x, double y, double z) {
    double rx = x - R[R_BX], ry = y - R[R_BY], rz = z - R[R_BZ];
    double r = hypot(rx, ry);
    double az = remainder_py(atan2(ry, rx) - R[R_BASEYAW] + M_PI, 2 * M_PI) - M_PI;
    if (!(r >= R[R_R0] && r <= R[R_RLAST] && rz >= R[R_Z0] && rz <= R[R_ZLAST] && az >= R[R_AZLO] && az <= R[R_AZHI]))
        return 0;
    long nr = (long)R[R_NR], nz = (long)R[R_NZ];
    long i = (long)((r - R[R_R0]) / R[R_DR]), k = (long)((rz - R[R_Z0]) / R[R_DZ]);
    i = i < 0 ? 0 : i > nr - 2 ? nr - 2 : i;
    k = k < 0 ? 0 : k > nz - 2 ? nz - 2 : k;
    return ok[i * nz + k] && ok[(i + 1) * nz + k] && ok[i * nz + k + 1] && ok[(i + 1) * nz + k + 1];
}

/* The highest top face under (x, y): its scene index (-1: the table) and height (0 for the table). */
static void support(const double *F, Py_ssize_t nf, double x, double y, long *index, double *height) {
    long best = -1;
    double top = -INFINITY;
    for (Py_ssize_t f = 0; f < nf; f++) {
        const double *row = F + f * F_COUNT;
        double dx = x - row[F_CX], dy = y - row[F_CY];
        int kind = (int)row[F_KIND], inside;
        if (kind == FACE_BOX) {
            double lx = dx * row[F_R00] + dy * row[F_R10], ly = dx * row[F_R01] + dy * row[F_R11];
            inside = fabs(lx) <= row[F_HX] && fabs(ly) <= row[F_HY];
        } else if (kind == FACE_ROUND) {
            inside = dx * dx + dy * dy <= row[F_RADIUS2];
        } else {
            inside = x >= row[F_LOX] && x <= row[F_HIX] && y >= row[F_LOY] && y <= row[F_HIY];
        }
        if (inside && row[F_TOP] > 0.0 && row[F_TOP] > top) {
            top = row[F_TOP];
            best = (long)row[F_INDEX];
        }
    }
    *index = best;
    *height = best >= 0 ? top : 0.0;
}

/* Within the margin of another object at some yaw: 1 surely, 0 surely not, or 2 when only the
   pairs appended to `asks` (pybullet's to judge) can tell. */
static int collides(const double *S, const double *O, Py_ssize_t no, const double *ext, const double *turned,
                    Py_ssize_t nk, const double *core, const double *p, Py_ssize_t n, PyObject *asks) {
    double margin = S[S_MARGIN], band = S[S_BAND];
    long skip = (long)S[S_SKIP];
    int any_near = 0;
    for (Py_ssize_t m = 0; m < no; m++) {
        const double *o = O + m * O_COUNT;
        if (m == skip) continue;
        double apart = -INFINITY;
        for (int a = 0; a < 3; a++) {
            double reach = S[S_REACH_X + a];
            apart = maxd(apart, maxd((o[O_LO + a] - reach) - p[a], p[a] - (o[O_HI + a] + reach)));
        }
        if (!(apart < margin)) continue;
        any_near = 1;
        if (o[O_MODELLED] != 0.0 && distance(core, p[0], p[1], p[2], o + O_PRISM, margin) < margin - band) return 1;
    }
    if (!any_near) return 0;
    Py_ssize_t start = PyList_GET_SIZE(asks);
    for (Py_ssize_t k = 0; k < nk; k++) {
        const double *e = ext + 3 * k;
        for (Py_ssize_t m = 0; m < no; m++) {
            const double *o = O + m * O_COUNT;
            if (m == skip) continue;
            double sep = -INFINITY;
            for (int a = 0; a < 3; a++)
                sep = maxd(sep, maxd(o[O_LO + a] - (p[a] + e[a]), (p[a] - e[a]) - o[O_HI + a]));
            if (!(sep < margin)) continue;
            int ask = 1;
            if (o[O_MODELLED] != 0.0) {
                double d = distance(turned + k * P_COUNT, p[0], p[1], p[2], o + O_PRISM, margin + band);
                if (d < margin - band) {
                    if (PyList_SetSlice(asks, start, PyList_GET_SIZE(asks), NULL) < 0) return -1;
                    return 1;
                }
                ask = fabs(d - margin) <= band;
            }
            if (ask) {
                PyObject *t = Py_BuildValue("(nnn)", n, k, m);
                if (t == NULL || PyList_Append(asks, t) < 0) {
                    Py_XDECREF(t);
                    return -1;
                }
                Py_DECREF(t);
            }
        }
    }
    return PyList_GET_SIZE(asks) > start ? 2 : 0;
}

static int need(Py_buffer *b, Py_ssize_t unit, const char *name) {
    if (b->len % unit != 0) {
        PyErr_Format(PyExc_ValueError, "%s: %zd bytes is not a whole number of rows of %zd", name, b->len, unit);
        return 0;
    }
    return 1;
}

PyDoc_STRVAR(check_doc,
             "check(scalars, faces, reach, reach_ok, others, extents, turned, core, positions, codes, rest) -> asks\n\n"
             "Verdict codes (int32) and resting positions (float64, N x 3) into `codes` and `rest`; the\n"
             "(candidate, yaw, object) pairs pybullet must judge, for candidates whose code is OK.");

static PyObject *check(PyObject *self, PyObject *args) {
    Py_buffer b[11];
    memset(b, 0, sizeof b);
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*y*y*y*y*w*w*", &b[0], &b[1], &b[2], &b[3], &b[4], &b[5], &b[6], &b[7],
                          &b[8], &b[9], &b[10]))
        return NULL;
    PyObject *asks = NULL;
    const double *S = b[0].buf, *F = b[1].buf, *R = b[2].buf, *O = b[4].buf, *ext = b[5].buf, *turned = b[6].buf,
                 *core = b[7].buf, *pos = b[8].buf;
    const unsigned char *ok = b[3].buf;
    int *codes = b[9].buf;
    double *rest = b[10].buf;
    if (b[0].len != S_COUNT * 8 || b[2].len != R_COUNT * 8 || b[7].len != P_COUNT * 8) {
        PyErr_SetString(PyExc_ValueError, "scalars, reach or core has the wrong length");
        goto done;
    }
    if (!need(&b[1], F_COUNT * 8, "faces") || !need(&b[4], O_COUNT * 8, "others") || !need(&b[5], 3 * 8, "extents") ||
        !need(&b[6], P_COUNT * 8, "turned") || !need(&b[8], 3 * 8, "positions"))
        goto done;
    Py_ssize_t nf = b[1].len / (F_COUNT * 8), no = b[4].len / (O_COUNT * 8), nk = b[5].len / 24, n = b[8].len / 24;
    double nr = R[R_NR], nz = R[R_NZ]; /* the grid's nodes: at least 2 x 2, and reach_ok holds them all */
    if (!(nr >= 2 && nz >= 2 && nr <= 1 << 20 && nz <= 1 << 20 && nr == floor(nr) && nz == floor(nz))) {
        PyErr_SetString(PyExc_ValueError, "reach: the grid must have 2 to 2**20 whole nodes along each axis");
        goto done;
    }
    if (b[6].len / (P_COUNT * 8) != nk || b[9].len != n * 4 || b[10].len != n * 24 ||
        b[3].len != (Py_ssize_t)nr * (Py_ssize_t)nz) {
        PyErr_SetString(PyExc_ValueError, "turned, codes, rest or reach_ok does not match the others");
        goto done;
    }
    asks = PyList_New(0);
    if (asks == NULL) goto done;
    int stack = S[S_STACK] != 0.0;
    long reference = (long)S[S_REFERENCE];
    double depth = R[R_DEPTH];
    for (Py_ssize_t i = 0; i < n; i++) {
        const double *p = pos + 3 * i;
        double *q = rest + 3 * i;
        if (!(isfinite(p[0]) && isfinite(p[1]))) {
            codes[i] = OFF_TABLE;
            q[0] = p[0], q[1] = p[1], q[2] = p[2];
            continue;
        }
        long on;
        double height;
        support(F, nf, p[0], p[1], &on, &height);
        q[0] = p[0], q[1] = p[1], q[2] = height + S[S_EXT_Z];
        int code = OK;
        if (stack) {
            if (fabs(p[0]) > S[S_HALF_X] || fabs(p[1]) > S[S_HALF_Y]) code = OFF_TABLE;
        } else if (fabs(p[0]) + S[S_EXT_X] > S[S_HALF_X] + S[S_EPS] || fabs(p[1]) + S[S_EXT_Y] > S[S_HALF_Y] + S[S_EPS]) {
            code = OFF_TABLE;
        }
        if (code == OK && stack && on != reference) code = UNSTABLE;
        if (code == OK) {
            double grasp = q[2] + S[S_EXT_Z] - depth;
            if (!(reachable(R, ok, q[0], q[1], grasp) && reachable(R, ok, q[0], q[1], grasp + R[R_APPROACH])))
                code = UNREACHABLE;
        }
        if (code == OK && !stack && on >= 0) code = COLLISION;
        if (code == OK) {
            int hit = collides(S, O, no, ext, turned, nk, core, q, i, asks);
            if (hit < 0) {
                Py_CLEAR(asks);
                goto done;
            }
            if (hit == 1) code = COLLISION;
        }
        codes[i] = code;
    }
done:
    for (int i = 0; i < 11; i++) PyBuffer_Release(&b[i]);
    return asks;
}

PyDoc_STRVAR(lookup_doc, "lookup(codes, table) -> list: [table[c] for c in codes], codes int32 (the verdicts' enums).");

static PyObject *lookup(PyObject *self, PyObject *args) {
    Py_buffer b;
    PyObject *table;
    if (!PyArg_ParseTuple(args, "y*O!", &b, &PyTuple_Type, &table)) return NULL;
    PyObject *out = NULL;
    if (b.len % 4 != 0) {
        PyErr_SetString(PyExc_ValueError, "codes is not int32");
        goto done;
    }
    Py_ssize_t n = b.len / 4, size = PyTuple_GET_SIZE(table);
    const int *codes = b.buf;
    out = PyList_New(n);
    if (out == NULL) goto done;
    for (Py_ssize_t i = 0; i < n; i++) {
        if (codes[i] < 0 || codes[i] >= size) {
            PyErr_Format(PyExc_ValueError, "code %d is not in the table", codes[i]);
            Py_CLEAR(out);
            goto done;
        }
        PyObject *item = PyTuple_GET_ITEM(table, codes[i]);
        Py_INCREF(item);
        PyList_SET_ITEM(out, i, item);
    }
done:
    PyBuffer_Release(&b);
    return out;
}

static PyMethodDef methods[] = {{"check", check, METH_VARARGS, check_doc},
                                {"lookup", lookup, METH_VARARGS, lookup_doc},
                                {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "sim._native",
                                    "The feasibility check's inner loop, compiled (sim/_native.c).", -1, methods,
                                    NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__native(void) { return PyModule_Create(&module); }
