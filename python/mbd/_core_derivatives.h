/*
 * _core_derivatives.h - part of _core.c: the Model methods and module functions over
 * mbd_derivatives.h (derivatives of the dynamics, the regressor, identification).
 *
 * The state methods take one state or a batch like the algorithms of _core.c and return a
 * tuple of arrays, each (shape) or (N, shape); the identification functions take numpy
 * arrays and do not need a model.
 */

enum deriv_kind { DV_ID, DV_BASE, DV_LOAD, DV_FD, DV_REG };

static PyObject *deriv_common(ModelObject *self, PyObject *const *args, Py_ssize_t nargs,
                              PyObject *kwnames, enum deriv_kind kind)
{
    static const char *const n_id[] = {"q", "qd", "qdd", "loads"};
    static const char *const n_fd[] = {"q", "qd", "tau", "loads"};
    static const char *const n_ld[] = {"q", "loads"};
    static const char *const n_reg[] = {"q", "qd", "qdd"};
    static const char *const fnames[] = {"inverse_dynamics_derivatives",
                                         "base_wrench_derivatives", "load_derivatives",
                                         "forward_dynamics_derivatives", "regressor"};
    PyObject *a[4] = {NULL, NULL, NULL, NULL};
    PyObject *q, *qd = NULL, *x = NULL, *loads = NULL;
    int rc;
    if (kind == DV_LOAD) {
        rc = parse_args(fnames[kind], args, nargs, kwnames, n_ld, 2, 2, a);
        q = a[0], loads = a[1];
    } else if (kind == DV_REG) {
        rc = parse_args(fnames[kind], args, nargs, kwnames, n_reg, 3, 1, a);
        q = a[0], qd = a[1], x = a[2];
    } else {
        rc = parse_args(fnames[kind], args, nargs, kwnames, kind == DV_FD ? n_fd : n_id, 4, 1,
                        a);
        q = a[0], qd = a[1], x = a[2], loads = a[3];
    }
    if (rc)
        return NULL;
    mbd_data *d = model_data(self);
    state_args s;
    if (!d || state_get(self, q, kind == DV_LOAD ? NULL : qd, kind == DV_LOAD ? NULL : x,
                        kind == DV_LOAD ? NULL : kind == DV_FD ? "tau" : "qdd", loads,
                        kind != DV_REG, &s))
        return NULL;
    const npy_intp nv = self->nv, nl6 = 6 * (npy_intp)s.loads.count, np10 = 10 * self->nbody;
    npy_intp dims[4][2];
    int nd[4], nout;
    switch (kind) {
    case DV_ID:
        nout = 2, nd[0] = nd[1] = 2;
        dims[0][0] = dims[0][1] = dims[1][0] = dims[1][1] = nv;
        break;
    case DV_BASE:
        nout = 2, nd[0] = nd[1] = 2;
        dims[0][0] = dims[1][0] = 6, dims[0][1] = dims[1][1] = nv;
        break;
    case DV_LOAD:
        nout = 2, nd[0] = nd[1] = 2;
        dims[0][0] = nv, dims[1][0] = 6, dims[0][1] = dims[1][1] = nl6;
        break;
    case DV_FD:
        nout = 4, nd[0] = 1, nd[1] = nd[2] = nd[3] = 2;
        dims[0][0] = nv;
        for (int i = 1; i < 4; i++)
            dims[i][0] = dims[i][1] = nv;
        break;
    default:
        nout = 2, nd[0] = nd[1] = 2;
        dims[0][0] = nv, dims[1][0] = 6, dims[0][1] = dims[1][1] = np10;
        break;
    }
    PyArrayObject *o[4] = {NULL, NULL, NULL, NULL};
    double *p[4] = {NULL, NULL, NULL, NULL};
    npy_intp size[4];
    PyObject *result = NULL;
    double *zero = NULL;
    for (int i = 0; i < nout; i++) {
        if (!(o[i] = out_get(NULL, s.batched, s.N, nd[i], dims[i], "out")))
            goto done;
        p[i] = (double *)PyArray_DATA(o[i]);
        size[i] = dims[i][0] * (nd[i] == 2 ? dims[i][1] : 1);
    }
    if (kind == DV_FD && !s.x.p) {   /* tau None is zero; the library takes it as required */
        if (!(zero = PyMem_Calloc((size_t)(nv > 0 ? nv : 1), sizeof *zero))) {
            PyErr_NoMemory();
            goto done;
        }
    }
    outcome oc;
    outcome_init(&oc);
    held hold;
    const npy_intp n_run = outcome_hold(&oc, self, s.batched, s.N, &hold);
    for (npy_intp k = 0; k < n_run; k++) {
        const double *qk = vin_row(&s.q, k), *qdk = vin_row(&s.qd, k), *xk = vin_row(&s.x, k);
        const mbd_load *lk = lin_row(&s.loads, k);
        const int nl = s.loads.count;
        double *r0 = p[0] + k * size[0], *r1 = p[1] + k * size[1];
        int st;
        switch (kind) {
        case DV_ID:
            st = mbd_inverse_dynamics_derivatives(self->m, d, qk, qdk, xk, lk, nl, r0, r1);
            break;
        case DV_BASE:
            st = mbd_base_wrench_derivatives(self->m, d, qk, qdk, xk, lk, nl, r0, r1);
            break;
        case DV_LOAD:
            st = mbd_load_derivatives(self->m, d, qk, lk, nl, r0, r1);
            break;
        case DV_FD:
            st = mbd_forward_dynamics_derivatives(self->m, d, qk, qdk, xk ? xk : zero, lk, nl,
                                                  r0, r1, p[2] + k * size[2],
                                                  p[3] + k * size[3]);
            break;
        default:
            st = mbd_regressor(self->m, d, qk, qdk, xk, r0, r1);
            break;
        }
        if (outcome_add(&oc, st, k))
            break;
    }
    outcome_release(&hold);
    if (outcome_finish(&oc, s.batched))
        goto done;
    result = nout == 2 ? PyTuple_Pack(2, o[0], o[1]) : PyTuple_Pack(4, o[0], o[1], o[2], o[3]);
done:
    for (int i = 0; i < 4; i++)
        Py_XDECREF(o[i]);
    PyMem_Free(zero);
    state_release(&s);
    return result;
}

#define DERIV_METHOD(fn, kind)                                                                \
    static PyObject *Model_##fn(ModelObject *self, PyObject *const *args, Py_ssize_t nargs,    \
                                PyObject *kwnames)                                            \
    {                                                                                         \
        return deriv_common(self, args, nargs, kwnames, kind);                                \
    }
DERIV_METHOD(inverse_dynamics_derivatives, DV_ID)
DERIV_METHOD(base_wrench_derivatives, DV_BASE)
DERIV_METHOD(load_derivatives, DV_LOAD)
DERIV_METHOD(forward_dynamics_derivatives, DV_FD)
DERIV_METHOD(regressor, DV_REG)

static PyObject *Model_parameters(ModelObject *self, PyObject *unused)
{
    (void)unused;
    if (!model_data(self))
        return NULL;
    npy_intp n = 10 * (npy_intp)self->nbody;
    PyArrayObject *pi = (PyArrayObject *)PyArray_SimpleNew(1, &n, NPY_DOUBLE);
    if (!pi)
        return NULL;
    int st = mbd_model_parameters(self->m, (double *)PyArray_DATA(pi));
    if (st < 0) {
        Py_DECREF(pi);
        return raise_status(st, NULL);
    }
    return (PyObject *)pi;
}

/* _with_parameters(target, pi): target (a new, empty Model) gets this model with the
 * inertial parameters pi; returns the status (0 or MBD_WARNING). */
static PyObject *Model_with_parameters(ModelObject *self, PyObject *args)
{
    PyObject *target, *pi_obj;
    if (!PyArg_ParseTuple(args, "O!O", &ModelType, &target, &pi_obj))
        return NULL;
    ModelObject *t = (ModelObject *)target;
    if (!model_data(self) || model_mutable(t))
        return NULL;
    vin pi;
    if (vin_get(pi_obj, 10 * (npy_intp)self->nbody, "pi", "10 nbody", 1, &pi))
        return NULL;
    if (pi.batched) {
        vin_release(&pi);
        PyErr_SetString(PyExc_ValueError, "pi must have shape (10 nbody,)");
        return NULL;
    }
    mbd_model *m = NULL;
    int st = mbd_model_with_parameters(self->m, pi.p, &m);
    vin_release(&pi);
    if (st < 0)
        return raise_status(st, NULL);
    mbd_model_free(t->m);
    t->m = m;
    t->finalized = 1;
    model_refresh_sizes(t);
    return PyLong_FromLong(st);
}

/* A 2-D float64 matrix argument (rows, cols). */
static PyArrayObject *get_matrix(PyObject *obj, const char *name, npy_intp rows, npy_intp cols)
{
    PyArrayObject *a = as_doubles(obj, name);
    if (!a)
        return NULL;
    if (PyArray_NDIM(a) != 2 || (rows >= 0 && PyArray_DIM(a, 0) != rows) ||
        (cols >= 0 && PyArray_DIM(a, 1) != cols)) {
        PyObject *shape = PyObject_GetAttrString((PyObject *)a, "shape");
        if (shape)
            PyErr_Format(PyExc_ValueError, "%s must be a matrix (%s, %s); got shape %S", name,
                         rows >= 0 ? "rows of W" : "rows", cols >= 0 ? "cols of W" : "cols",
                         shape);
        Py_XDECREF(shape);
        Py_DECREF(a);
        return NULL;
    }
    return a;
}

/* A 1-D float64 vector of length n. */
static PyArrayObject *get_vector(PyObject *obj, const char *name, npy_intp n)
{
    PyArrayObject *a = as_doubles(obj, name);
    if (!a)
        return NULL;
    if (PyArray_NDIM(a) != 1 || PyArray_DIM(a, 0) != n) {
        PyErr_Format(PyExc_ValueError, "%s must have shape (%ld,)", name, (long)n);
        Py_DECREF(a);
        return NULL;
    }
    return a;
}

static int check_int_size(npy_intp n, const char *name)
{
    if (n > 2147483647 / 16) {
        PyErr_Format(PyExc_ValueError, "%s is too large", name);
        return -1;
    }
    return 0;
}

static PyObject *mod_base_parameters(PyObject *mod, PyObject *const *args, Py_ssize_t nargs,
                                     PyObject *kwnames)
{
    (void)mod;
    static const char *const names[] = {"W", "tol"};
    PyObject *a[2];
    if (parse_args("base_parameters", args, nargs, kwnames, names, 2, 1, a))
        return NULL;
    double tol = 0.0;
    if (a[1] && get_double(a[1], "tol", &tol))
        return NULL;
    PyArrayObject *W = get_matrix(a[0], "W", -1, -1);
    if (!W)
        return NULL;
    const npy_intp rows = PyArray_DIM(W, 0), cols = PyArray_DIM(W, 1);
    PyObject *result = NULL;
    int *ind = NULL;
    double *K = NULL;
    if (check_int_size(rows, "W") || check_int_size(cols, "W"))
        goto done;
    ind = PyMem_Malloc((size_t)(cols > 0 ? cols : 1) * sizeof *ind);
    K = PyMem_Malloc((size_t)(cols * cols > 0 ? cols * cols : 1) * sizeof *K);
    if (!ind || !K) {
        PyErr_NoMemory();
        goto done;
    }
    int rank = 0, st;
    Py_BEGIN_ALLOW_THREADS
    st = mbd_base_parameters((const double *)PyArray_DATA(W), (int)rows, (int)cols, tol, &rank,
                             ind, K);
    Py_END_ALLOW_THREADS
    if (st < 0) {
        raise_status(st, NULL);
        goto done;
    }
    if (st > 0 && warn_status(NULL) < 0)
        goto done;
    npy_intp r = rank;
    PyArrayObject *ia = (PyArrayObject *)PyArray_SimpleNew(1, &r, NPY_INTP);
    PyObject *Ka = new_matrix(rank, (int)cols, K);
    if (ia)
        for (npy_intp i = 0; i < r; i++)
            ((npy_intp *)PyArray_DATA(ia))[i] = ind[i];
    if (ia && Ka)
        result = Py_BuildValue("(iOO)", rank, ia, Ka);
    Py_XDECREF(ia);
    Py_XDECREF(Ka);
done:
    PyMem_Free(ind);
    PyMem_Free(K);
    Py_DECREF(W);
    return result;
}

/* identify(W, y, K, independent, weights=None, pi_prior=None, prior_std=0.0, std_dev=False,
 *          full=True) -> (beta, pi or None, report dict) */
static PyObject *mod_identify(PyObject *mod, PyObject *const *args, Py_ssize_t nargs,
                              PyObject *kwnames)
{
    (void)mod;
    static const char *const names[] = {"W", "y", "K", "independent", "weights", "pi_prior",
                                        "prior_std", "full"};
    PyObject *a[8];
    if (parse_args("identify", args, nargs, kwnames, names, 8, 4, a))
        return NULL;
    double prior_std = 0.0;
    int full = 1;
    if ((a[6] && get_double(a[6], "prior_std", &prior_std)) ||
        (a[7] && (full = PyObject_IsTrue(a[7])) < 0))
        return NULL;
    PyArrayObject *W = NULL, *y = NULL, *K = NULL, *w = NULL, *prior = NULL, *ind = NULL;
    PyObject *result = NULL;
    int *indc = NULL;
    double *beta = NULL, *pi = NULL, *sd = NULL;
    if (!(W = get_matrix(a[0], "W", -1, -1)))
        goto done;
    const npy_intp rows = PyArray_DIM(W, 0), cols = PyArray_DIM(W, 1);
    if (check_int_size(rows, "W") || check_int_size(cols, "W") ||
        !(y = get_vector(a[1], "y", rows)) || !(K = get_matrix(a[2], "K", -1, cols)))
        goto done;
    const npy_intp rank = PyArray_DIM(K, 0);
    ind = (PyArrayObject *)PyArray_FROMANY(a[3], NPY_INTP, 1, 1, NPY_ARRAY_CARRAY_RO);
    if (!ind)
        goto done;
    if (PyArray_DIM(ind, 0) != rank) {
        PyErr_Format(PyExc_ValueError, "independent must have the rank (%ld) entries of K's "
                     "rows; got %ld", (long)rank, (long)PyArray_DIM(ind, 0));
        goto done;
    }
    if ((a[4] && !(w = get_vector(a[4], "weights", rows))) ||
        (a[5] && !(prior = get_vector(a[5], "pi_prior", cols))))
        goto done;
    const int want_pi = full && cols % 10 == 0;
    indc = PyMem_Malloc((size_t)(rank > 0 ? rank : 1) * sizeof *indc);
    beta = PyMem_Malloc((size_t)(rank > 0 ? rank : 1) * sizeof *beta);
    sd = PyMem_Malloc((size_t)(rank > 0 ? rank : 1) * sizeof *sd);
    pi = PyMem_Malloc((size_t)(cols > 0 ? cols : 1) * sizeof *pi);
    if (!indc || !beta || !sd || !pi) {
        PyErr_NoMemory();
        goto done;
    }
    for (npy_intp i = 0; i < rank; i++) {
        npy_intp v = ((const npy_intp *)PyArray_DATA(ind))[i];
        if (v < 0 || v >= cols) {
            PyErr_Format(PyExc_ValueError, "independent[%ld] = %ld is not a column of W "
                         "(0..%ld)", (long)i, (long)v, (long)cols - 1);
            goto done;
        }
        indc[i] = (int)v;
    }
    mbd_identification rep;
    memset(&rep, 0, sizeof rep);
    rep.std_dev = sd;
    rep.prior_std = prior_std;
    int st;
    Py_BEGIN_ALLOW_THREADS
    st = mbd_identify((const double *)PyArray_DATA(W), (const double *)PyArray_DATA(y),
                      w ? (const double *)PyArray_DATA(w) : NULL, (int)rows, (int)cols,
                      (const double *)PyArray_DATA(K), indc, (int)rank,
                      prior ? (const double *)PyArray_DATA(prior) : NULL, beta,
                      want_pi ? pi : NULL, &rep);
    Py_END_ALLOW_THREADS
    if (st < 0) {
        raise_status(st, NULL);
        goto done;
    }
    if (st > 0 && warn_status(NULL) < 0)
        goto done;
    PyObject *b = new_vector((int)rank, beta);
    PyObject *p = want_pi ? new_vector((int)cols, pi) : (Py_INCREF(Py_None), Py_None);
    PyObject *s = new_vector((int)rank, sd);
    PyObject *r = s ? Py_BuildValue("{s:i,s:d,s:d,s:O,s:d,s:i,s:i,s:d,s:O}", "rank", rep.rank,
                                    "condition", rep.condition, "residual_rms",
                                    rep.residual_rms, "physical",
                                    rep.physical ? Py_True : Py_False, "min_eigenvalue",
                                    rep.min_eigenvalue, "worst_body", rep.worst_body,
                                    "iterations", rep.iterations, "base_mismatch",
                                    rep.base_mismatch, "std_dev", s)
                    : NULL;
    if (b && p && r)
        result = PyTuple_Pack(3, b, p, r);
    Py_XDECREF(b);
    Py_XDECREF(p);
    Py_XDECREF(s);
    Py_XDECREF(r);
done:
    Py_XDECREF(W);
    Py_XDECREF(y);
    Py_XDECREF(K);
    Py_XDECREF(w);
    Py_XDECREF(prior);
    Py_XDECREF(ind);
    PyMem_Free(indc);
    PyMem_Free(beta);
    PyMem_Free(sd);
    PyMem_Free(pi);
    return result;
}

static PyObject *mod_pseudo_inertia_min_eigenvalue(PyObject *mod, PyObject *arg)
{
    (void)mod;
    PyArrayObject *pi = as_doubles(arg, "pi");
    if (!pi)
        return NULL;
    if (PyArray_NDIM(pi) != 1 || PyArray_DIM(pi, 0) % 10 != 0 ||
        check_int_size(PyArray_DIM(pi, 0), "pi")) {
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_ValueError, "pi must have shape (10 nbody,)");
        Py_DECREF(pi);
        return NULL;
    }
    double e = 0.0;
    int body = -1;
    int st = mbd_pseudo_inertia_min_eigenvalue((const double *)PyArray_DATA(pi),
                                               (int)(PyArray_DIM(pi, 0) / 10), &e, &body);
    Py_DECREF(pi);
    if (st < 0)
        return raise_status(st, NULL);
    return Py_BuildValue("(di)", e, body);
}

#define DERIV_METHODS                                                                         \
    {"inverse_dynamics_derivatives",                                                          \
     (PyCFunction)(void (*)(void))Model_inverse_dynamics_derivatives, FAST,                   \
     "inverse_dynamics_derivatives(q, qd=None, qdd=None, loads=None) -> (dtau_dq, dtau_dqd)\n" \
     "\nmbd_inverse_dynamics_derivatives: (nv, nv) each, or (N, nv, nv) for a batch.\n"       \
     "Column j is the derivative along velocity coordinate j (q (+) t e_j); for every\n"      \
     "joint but the free joint that is d/dq_j. Loads are held as given (world-axes ones\n"    \
     "fixed in the world, body-axes ones moving with the body). dtau/dqdd is mass_matrix."},  \
        {"base_wrench_derivatives",                                                           \
         (PyCFunction)(void (*)(void))Model_base_wrench_derivatives, FAST,                    \
         "base_wrench_derivatives(q, qd=None, qdd=None, loads=None) -> (dw_dq, dw_dqd)\n\n"    \
         "Derivatives of base_wrench (world axes, world origin, [torque; force]): (6, nv)\n"  \
         "each, or (N, 6, nv)."},                                                             \
        {"load_derivatives", (PyCFunction)(void (*)(void))Model_load_derivatives, FAST,       \
         "load_derivatives(q, loads) -> (dtau_dload, dw_dload)\n\n"                           \
         "dtau/dload (nv, 6 nloads) and the base wrench's dw/dload (6, 6 nloads): load l's\n" \
         "six columns are its torque (x, y, z) then its force, in its vector_axes."},         \
        {"forward_dynamics_derivatives",                                                      \
         (PyCFunction)(void (*)(void))Model_forward_dynamics_derivatives, FAST,               \
         "forward_dynamics_derivatives(q, qd=None, tau=None, loads=None)\n"                   \
         "    -> (qdd, dqdd_dq, dqdd_dqd, dqdd_dtau)\n\n"                                     \
         "qdd (nv,) and its derivatives (nv, nv) each (dqdd/dtau = M^-1), through the\n"      \
         "tree-sparse factorisation; a batch gives (N, nv) and (N, nv, nv)."},                \
        {"regressor", (PyCFunction)(void (*)(void))Model_regressor, FAST,                     \
         "regressor(q, qd=None, qdd=None) -> (Y, Y_base)\n\n"                                 \
         "The inertial-parameter regressor: tau = Y pi (without loads and armature) and\n"    \
         "base_wrench = Y_base pi, Y (nv, 10 nbody), Y_base (6, 10 nbody), or (N, ...) for\n" \
         "a batch; pi is parameters()."},                                                     \
        {"parameters", (PyCFunction)Model_parameters, METH_NOARGS,                            \
         "parameters() -> pi\n\nThe model's inertial parameters (10 nbody,): per body m, m "  \
         "c_x, m c_y, m c_z,\nthen the inertia about the body origin I_xx, I_xy, I_xz, I_yy, " \
         "I_yz, I_zz."},                                                                      \
        {"_with_parameters", (PyCFunction)Model_with_parameters, METH_VARARGS, NULL},

#define DERIV_FUNCTIONS                                                                       \
    {"base_parameters", (PyCFunction)(void (*)(void))mod_base_parameters, FAST,               \
     "base_parameters(W, tol=0.0) -> (rank, independent, K)\n\n"                              \
     "The base parameters of a stacked regressor W (rows, cols) by QR with column\n"          \
     "pivoting (mbd_base_parameters): its rank r, r independent columns (int array) and\n"    \
     "K (r, cols) with beta = K pi and W pi = W[:, independent] beta for every pi.\n"         \
     "tol <= 0: 1e-9 (pivots above tol times the first count)."},                             \
        {"identify", (PyCFunction)(void (*)(void))mod_identify, FAST,                         \
         "identify(W, y, K, independent, weights=None, pi_prior=None, prior_std=0.0,\n"       \
         "         full=True) -> (beta, pi, report)\n\n"                                      \
         "Weighted least squares for the base parameters beta (mbd_identify), then (full\n"   \
         "and cols a multiple of 10) physical full parameters pi nearest pi_prior (else\n"    \
         "None). prior_std > 0 with pi_prior: a Gaussian prior on beta. report is a dict:\n"  \
         "rank, condition, residual_rms, physical, min_eigenvalue, worst_body, iterations,\n" \
         "base_mismatch, std_dev (rank,). A projection onto physical parameters issues\n"     \
         "MbdWarning."},                                                                      \
        {"pseudo_inertia_min_eigenvalue", (PyCFunction)mod_pseudo_inertia_min_eigenvalue,     \
         METH_O,                                                                              \
         "pseudo_inertia_min_eigenvalue(pi) -> (min_eig, body)\n\nThe smallest eigenvalue of " \
         "the bodies' pseudo-inertias (< 0: not physical) and\nthe body where it is."},
