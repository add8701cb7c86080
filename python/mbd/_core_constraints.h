/*
 * _core_constraints.h - mbd.Constraints: a constraint set (mbd_constraints.h) on a model,
 * solved in the model's workspace. Included once by _core.c, after the Model type.
 *
 * Python time functions (prescribed coordinates) and row functions are called from inside
 * the solve; they get copies of q and qd. An exception in one makes the solve fail and is
 * raised once the library has returned. A solve holds the model's workspace (with the
 * GIL: the callbacks need it), so a callback cannot use the same model's algorithms.
 */

typedef struct ConsObject ConsObject;

/* The context of one Python callback (owned by the set, freed with it). */
typedef struct cons_callback {
    ConsObject *owner;   /* borrowed */
    PyObject *fn;        /* owned */
} cons_callback;

struct ConsObject {
    PyObject_HEAD
    ModelObject *model;
    mbd_constraints *cs;
    cons_callback **cb;
    int ncb, cap;
    int running;
    PyObject *exc_type, *exc_value, *exc_tb;
};

static PyTypeObject ConsType;

static void cons_store_exception(ConsObject *c)
{
    if (!c->exc_type)
        PyErr_Fetch(&c->exc_type, &c->exc_value, &c->exc_tb);
    else
        PyErr_Clear();
}

static void cons_time_fn(double t, void *ctx, double u[3])
{
    cons_callback *cb = ctx;
    u[0] = u[1] = u[2] = NAN;
    if (cb->owner->exc_type || !cb->fn)
        return;
    PyObject *r = PyObject_CallFunction(cb->fn, "d", t);
    if (!r) {
        cons_store_exception(cb->owner);
        return;
    }
    double v[3];
    if (get_fixed(r, 3, "the prescribed function's result (u, u', u'')", v) < 0)
        cons_store_exception(cb->owner);
    else
        memcpy(u, v, sizeof v);
    Py_DECREF(r);
}

static int cons_row_fn(const mbd_model *model, double t, const double *q, const double *qd,
                       void *ctx, double *w, double *w_tilde, double *w_bar, double *c)
{
    cons_callback *cb = ctx;
    ConsObject *o = cb->owner;
    if (o->exc_type || !cb->fn)
        return -1;
    const int nq = mbd_model_nq(model), nv = mbd_model_nv(model);
    PyObject *qa = new_vector(nq, q), *qda = new_vector(nv, qd);
    PyObject *r = qa && qda ? PyObject_CallFunction(cb->fn, "dOO", t, qa, qda) : NULL;
    Py_XDECREF(qa);
    Py_XDECREF(qda);
    if (!r) {
        cons_store_exception(o);
        return -1;
    }
    int rc = -1;
    if (!PyTuple_Check(r) || (PyTuple_GET_SIZE(r) != 3 && PyTuple_GET_SIZE(r) != 4)) {
        PyErr_SetString(PyExc_TypeError,
                        "a row function returns (w, w_tilde, w_bar) or (w, w_tilde, w_bar, c)");
    } else {
        vin wv;
        if (vin_get(PyTuple_GET_ITEM(r, 0), nv, "the row function's w", "nv", 1, &wv) == 0) {
            if (wv.batched)
                PyErr_SetString(PyExc_ValueError, "the row function's w must have shape (nv,)");
            else if (get_double(PyTuple_GET_ITEM(r, 1), "w_tilde", w_tilde) == 0 &&
                     get_double(PyTuple_GET_ITEM(r, 2), "w_bar", w_bar) == 0 &&
                     (PyTuple_GET_SIZE(r) == 3 ||
                      get_double(PyTuple_GET_ITEM(r, 3), "c", c) == 0)) {
                if (PyTuple_GET_SIZE(r) == 3)
                    *c = 0.0;
                memcpy(w, wv.p, (size_t)nv * sizeof *w);
                rc = 0;
            }
            vin_release(&wv);
        }
    }
    Py_DECREF(r);
    if (rc < 0)
        cons_store_exception(o);
    return rc;
}

static int Cons_init(ConsObject *self, PyObject *args, PyObject *kw)
{
    static char *names[] = {"model", NULL};
    PyObject *model;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "O!", names, &ModelType, &model))
        return -1;
    if (self->cs) {
        PyErr_SetString(PyExc_RuntimeError, "Constraints is already initialised");
        return -1;
    }
    ModelObject *mo = (ModelObject *)model;
    if (!model_data(mo))
        return -1;
    self->cs = mbd_constraints_create(mo->m);
    if (!self->cs) {
        raise_status(MBD_ERR_NOMEM, "Constraints");
        return -1;
    }
    Py_INCREF(mo);
    self->model = mo;
    return 0;
}

static int Cons_traverse(ConsObject *self, visitproc visit, void *arg)
{
    Py_VISIT(self->model);
    for (int i = 0; i < self->ncb; i++)
        Py_VISIT(self->cb[i]->fn);
    return 0;
}

static int Cons_clear(ConsObject *self)
{
    /* breaks reference cycles through the callbacks; a cleared callback fails its row */
    for (int i = 0; i < self->ncb; i++)
        Py_CLEAR(self->cb[i]->fn);
    return 0;
}

static void Cons_dealloc(ConsObject *self)
{
    PyObject_GC_UnTrack(self);
    mbd_constraints_free(self->cs);
    for (int i = 0; i < self->ncb; i++) {
        Py_XDECREF(self->cb[i]->fn);
        PyMem_Free(self->cb[i]);
    }
    PyMem_Free(self->cb);
    Py_CLEAR(self->model);
    Py_CLEAR(self->exc_type);
    Py_CLEAR(self->exc_value);
    Py_CLEAR(self->exc_tb);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static int cons_ready(ConsObject *self)
{
    if (!self->cs) {
        PyErr_SetString(PyExc_RuntimeError, "Constraints is not initialised");
        return -1;
    }
    if (self->running) {
        PyErr_SetString(PyExc_RuntimeError,
                        "the constraint set is being solved (called from its callback)");
        return -1;
    }
    return 0;
}

static cons_callback *cons_add_callback(ConsObject *self, PyObject *fn)
{
    if (!PyCallable_Check(fn)) {
        PyErr_SetString(PyExc_TypeError, "the function must be callable");
        return NULL;
    }
    if (self->ncb == self->cap) {
        int cap = self->cap ? 2 * self->cap : 8;
        cons_callback **p = PyMem_Realloc(self->cb, (size_t)cap * sizeof *p);
        if (!p) {
            PyErr_NoMemory();
            return NULL;
        }
        self->cb = p;
        self->cap = cap;
    }
    cons_callback *cb = PyMem_Malloc(sizeof *cb);
    if (!cb) {
        PyErr_NoMemory();
        return NULL;
    }
    cb->owner = self;
    Py_INCREF(fn);
    cb->fn = fn;
    self->cb[self->ncb++] = cb;
    return cb;
}

/* After a library call: a callback's exception first, then the status (warnings warn). */
static int cons_after(ConsObject *self, int st)
{
    self->running = 0;
    if (self->exc_type) {
        PyErr_Restore(self->exc_type, self->exc_value, self->exc_tb);
        self->exc_type = self->exc_value = self->exc_tb = NULL;
        return -1;
    }
    if (st < 0) {
        raise_status(st, NULL);
        return -1;
    }
    if (st > 0 && warn_status(NULL) < 0)
        return -1;
    return 0;
}

static PyObject *Cons_add_prescribed(ConsObject *self, PyObject *args, PyObject *kw)
{
    static char *names[] = {"dof", "fn", NULL};
    int dof;
    PyObject *fn = Py_None;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "i|O", names, &dof, &fn) || cons_ready(self))
        return NULL;
    cons_callback *cb = NULL;
    if (fn != Py_None && !(cb = cons_add_callback(self, fn)))
        return NULL;
    int row = -1;
    int st = mbd_constraints_add_prescribed(self->cs, dof, cb ? cons_time_fn : NULL, cb, &row);
    if (st < 0)
        return raise_status(st, NULL);
    return PyLong_FromLong(row);
}

/* _add_loop(body_a, pos_a, tb_a, body_b, pos_b, tb_b, rows) */
static PyObject *Cons_add_loop(ConsObject *self, PyObject *args)
{
    PyObject *pa, *ta, *pb, *tb;
    mbd_loop_def d = mbd_loop_default();
    if (!PyArg_ParseTuple(args, "iOOiOOI", &d.body_a, &pa, &ta, &d.body_b, &pb, &tb, &d.rows) ||
        cons_ready(self))
        return NULL;
    if (get_fixed(pa, 3, "pos_a", d.pos_a) || get_fixed(ta, 3, "tait_bryan_a", d.tait_bryan_a) ||
        get_fixed(pb, 3, "pos_b", d.pos_b) || get_fixed(tb, 3, "tait_bryan_b", d.tait_bryan_b))
        return NULL;
    int row = -1;
    int st = mbd_constraints_add_loop(self->cs, &d, &row);
    if (st < 0)
        return raise_status(st, NULL);
    return PyLong_FromLong(row);
}

static PyObject *cons_row(ConsObject *self, PyObject *args, PyObject *kw, int set)
{
    static char *n_add[] = {"w", "w_tilde", "w_bar", NULL};
    static char *n_set[] = {"row", "w", "w_tilde", "w_bar", NULL};
    PyObject *w;
    double wt = 0.0, wb = 0.0;
    int row = -1;
    int ok = set ? PyArg_ParseTupleAndKeywords(args, kw, "iO|dd", n_set, &row, &w, &wt, &wb)
                 : PyArg_ParseTupleAndKeywords(args, kw, "O|dd", n_add, &w, &wt, &wb);
    if (!ok || cons_ready(self))
        return NULL;
    vin wv;
    if (vin_get(w, self->model->nv, "w", "nv", 1, &wv))
        return NULL;
    if (wv.batched) {
        vin_release(&wv);
        PyErr_SetString(PyExc_ValueError, "w must have shape (nv,)");
        return NULL;
    }
    int st = set ? mbd_constraints_set_row(self->cs, row, wv.p, wt, wb)
                 : mbd_constraints_add_row(self->cs, wv.p, wt, wb, &row);
    vin_release(&wv);
    if (st < 0)
        return raise_status(st, NULL);
    if (set)
        Py_RETURN_NONE;
    return PyLong_FromLong(row);
}

static PyObject *Cons_add_row(ConsObject *self, PyObject *args, PyObject *kw)
{
    return cons_row(self, args, kw, 0);
}
static PyObject *Cons_set_row(ConsObject *self, PyObject *args, PyObject *kw)
{
    return cons_row(self, args, kw, 1);
}

static PyObject *Cons_add_row_function(ConsObject *self, PyObject *fn)
{
    if (cons_ready(self))
        return NULL;
    cons_callback *cb = cons_add_callback(self, fn);
    if (!cb)
        return NULL;
    int row = -1;
    int st = mbd_constraints_add_row_function(self->cs, cons_row_fn, cb, &row);
    if (st < 0)
        return raise_status(st, NULL);
    return PyLong_FromLong(row);
}

static PyObject *Cons_set_baumgarte(ConsObject *self, PyObject *args)
{
    double alpha, beta;
    if (!PyArg_ParseTuple(args, "dd", &alpha, &beta) || cons_ready(self))
        return NULL;
    int st = mbd_constraints_set_baumgarte(self->cs, alpha, beta);
    if (st < 0)
        return raise_status(st, NULL);
    Py_RETURN_NONE;
}

static PyObject *Cons_set_rank_tolerance(ConsObject *self, PyObject *arg)
{
    double tol;
    if (get_double(arg, "tol", &tol) || cons_ready(self))
        return NULL;
    int st = mbd_constraints_set_rank_tolerance(self->cs, tol);
    if (st < 0)
        return raise_status(st, NULL);
    Py_RETURN_NONE;
}

static PyObject *Cons_prepare(ConsObject *self, PyObject *unused)
{
    (void)unused;
    if (cons_ready(self))
        return NULL;
    int st = mbd_constraints_prepare(self->cs);
    if (st < 0)
        return raise_status(st, NULL);
    Py_RETURN_NONE;
}

static PyObject *Cons_get_solver(ConsObject *self, void *c)
{
    (void)c;
    if (cons_ready(self))
        return NULL;
    static const char *const n[] = {"auto", "dense", "sparse"};
    int s = (int)mbd_constraints_solver(self->cs);
    return PyUnicode_FromString(s >= 0 && s <= 2 ? n[s] : "auto");
}

static int Cons_set_solver(ConsObject *self, PyObject *v, void *c)
{
    (void)c;
    static const char *const n[] = {"auto", "dense", "sparse"};
    if (!v) {
        PyErr_SetString(PyExc_TypeError, "the solver cannot be deleted");
        return -1;
    }
    if (cons_ready(self))
        return -1;
    for (int i = 0; i < 3; i++)
        if (PyUnicode_Check(v) && PyUnicode_CompareWithASCIIString(v, n[i]) == 0) {
            int st = mbd_constraints_set_solver(self->cs, (mbd_solver)i);
            if (st < 0) {
                raise_status(st, NULL);
                return -1;
            }
            return 0;
        }
    PyErr_SetString(PyExc_ValueError, "solver must be 'auto', 'dense' or 'sparse'");
    return -1;
}

static PyObject *Cons_get_row_count(ConsObject *self, void *c)
{
    (void)c;
    return PyLong_FromLong(self->cs ? mbd_constraints_row_count(self->cs) : 0);
}

static Py_ssize_t Cons_len(ConsObject *self)
{
    return self->cs ? mbd_constraints_row_count(self->cs) : 0;
}

static PyObject *Cons_get_model(ConsObject *self, void *c)
{
    (void)c;
    PyObject *m = self->model ? (PyObject *)self->model : Py_None;
    Py_INCREF(m);
    return m;
}

/* solve(t, q, qd=None, tau=None, loads=None) -> (qdd, lam); t a number or (N,) */
static PyObject *Cons_solve(ConsObject *self, PyObject *const *args, Py_ssize_t nargs,
                            PyObject *kwnames)
{
    static const char *const names[] = {"t", "q", "qd", "tau", "loads", "out"};
    PyObject *a[6];
    if (parse_args("solve", args, nargs, kwnames, names, 6, 2, a) || cons_ready(self))
        return NULL;
    PyObject *out_q = NULL, *out_l = NULL;
    if (a[5]) {
        if (!PyTuple_Check(a[5]) || PyTuple_GET_SIZE(a[5]) != 2) {
            PyErr_SetString(PyExc_TypeError, "out must be a tuple (qdd, lam) of arrays");
            return NULL;
        }
        out_q = PyTuple_GET_ITEM(a[5], 0);
        out_l = PyTuple_GET_ITEM(a[5], 1);
    }
    ModelObject *mo = self->model;
    mbd_data *d = model_data(mo);
    state_args s;
    if (!d || state_get(mo, a[1], a[2], a[3], "tau", a[4], 1, &s))
        return NULL;
    double t1 = 0.0;
    PyArrayObject *ta = NULL;
    const double *tp = &t1;
    npy_intp tstride = 0;
    PyArrayObject *qdd = NULL, *lam = NULL;
    PyObject *result = NULL;
    if (PyFloat_Check(a[0]) || PyLong_Check(a[0])) {
        if (get_double(a[0], "t", &t1))
            goto done;
    } else {
        if (!(ta = as_doubles(a[0], "t")))
            goto done;
        if (PyArray_NDIM(ta) == 0) {
            t1 = *(const double *)PyArray_DATA(ta);
        } else if (PyArray_NDIM(ta) == 1) {
            if (s.batched && PyArray_DIM(ta, 0) != s.N) {
                PyErr_Format(PyExc_ValueError, "t has %ld times but q has %ld states",
                             (long)PyArray_DIM(ta, 0), (long)s.N);
                goto done;
            }
            s.N = PyArray_DIM(ta, 0);
            s.batched = 1;
            tp = (const double *)PyArray_DATA(ta);
            tstride = 1;
        } else {
            PyErr_SetString(PyExc_ValueError, "t must be a number or have shape (N,)");
            goto done;
        }
    }
    const npy_intp nv = mo->nv, m = mbd_constraints_row_count(self->cs);
    if (!(qdd = out_get(out_q, s.batched, s.N, 1, &nv, "out[0]")) ||
        !(lam = out_get(out_l, s.batched, s.N, 1, &m, "out[1]")))
        goto done;
    if (a[5] && (state_overlap(qdd, &s) || state_overlap(lam, &s) ||
                 ranges_overlap(qdd, PyArray_DATA(lam), (size_t)PyArray_NBYTES(lam)))) {
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_ValueError, "out[0] and out[1] must not share memory");
        goto done;
    }
    double *pq = PyArray_DATA(qdd), *pl = PyArray_DATA(lam);
    outcome oc;
    outcome_init(&oc);
    held h;
    const npy_intp n_run = outcome_hold(&oc, mo, 0, s.N, &h);
    self->running = 1;
    int st = 0;
    for (npy_intp k = 0; k < n_run; k++) {
        st = mbd_constraints_solve(self->cs, d, tp[k * tstride], vin_row(&s.q, k),
                                   vin_row(&s.qd, k), vin_row(&s.x, k), lin_row(&s.loads, k),
                                   s.loads.count, pq + k * nv, pl + k * m);
        if (self->exc_type || outcome_add(&oc, st, k))
            break;
    }
    outcome_release(&h);
    if (cons_after(self, 0) < 0 || outcome_finish(&oc, s.batched) < 0)
        goto done;
    result = PyTuple_Pack(2, (PyObject *)qdd, (PyObject *)lam);
done:
    self->running = 0;
    Py_XDECREF(qdd);
    Py_XDECREF(lam);
    Py_XDECREF(ta);
    state_release(&s);
    return result;
}

/* evaluate(t, q, qd=None) -> (Wt (m, nv), velocity_error (m,), position_error (m,)) */
static PyObject *Cons_evaluate(ConsObject *self, PyObject *const *args, Py_ssize_t nargs,
                               PyObject *kwnames)
{
    static const char *const names[] = {"t", "q", "qd"};
    PyObject *a[3];
    if (parse_args("evaluate", args, nargs, kwnames, names, 3, 2, a) || cons_ready(self))
        return NULL;
    double t;
    if (get_double(a[0], "t", &t))
        return NULL;
    ModelObject *mo = self->model;
    mbd_data *d = model_data(mo);
    state_args s;
    if (!d || state_get(mo, a[1], a[2], NULL, NULL, NULL, 0, &s))
        return NULL;
    if (s.batched) {
        state_release(&s);
        PyErr_SetString(PyExc_ValueError, "evaluate() takes one state");
        return NULL;
    }
    const npy_intp m = mbd_constraints_row_count(self->cs), nv = mo->nv;
    npy_intp dims[2] = {m, nv};
    PyArrayObject *W = (PyArrayObject *)PyArray_SimpleNew(2, dims, NPY_DOUBLE);
    PyArrayObject *ve = (PyArrayObject *)PyArray_SimpleNew(1, &m, NPY_DOUBLE);
    PyArrayObject *pe = (PyArrayObject *)PyArray_SimpleNew(1, &m, NPY_DOUBLE);
    PyObject *result = NULL;
    held h;
    if (W && ve && pe && model_hold(mo, 0, &h) == 0) {
        self->running = 1;
        int st = mbd_constraints_evaluate(self->cs, d, t, s.q.p, s.qd.p, PyArray_DATA(W),
                                          PyArray_DATA(ve), PyArray_DATA(pe));
        model_release(&h);
        if (cons_after(self, st) == 0)
            result = PyTuple_Pack(3, (PyObject *)W, (PyObject *)ve, (PyObject *)pe);
    }
    Py_XDECREF(W);
    Py_XDECREF(ve);
    Py_XDECREF(pe);
    state_release(&s);
    return result;
}

static PyObject *Cons_rank(ConsObject *self, PyObject *unused)
{
    (void)unused;
    if (cons_ready(self))
        return NULL;
    const int m = mbd_constraints_row_count(self->cs);
    int *rows = PyMem_Malloc((size_t)(m > 0 ? m : 1) * sizeof *rows);
    if (!rows)
        return PyErr_NoMemory();
    int rank = 0;
    int n = mbd_constraints_rank(self->cs, &rank, rows, m);
    if (n < 0) {
        PyMem_Free(rows);
        return raise_status(n, NULL);
    }
    PyObject *list = PyList_New(0);
    for (int i = 0; list && i < n && i < m; i++) {
        PyObject *v = PyLong_FromLong(rows[i]);
        if (!v || PyList_Append(list, v) < 0)
            Py_CLEAR(list);
        Py_XDECREF(v);
    }
    PyMem_Free(rows);
    return list ? Py_BuildValue("(iN)", rank, list) : NULL;
}

static PyObject *Cons_dependency(ConsObject *self, PyObject *arg)
{
    int row;
    if (get_int(arg, "row", &row) || cons_ready(self))
        return NULL;
    const int m = mbd_constraints_row_count(self->cs);
    int *rows = PyMem_Malloc((size_t)(m > 0 ? m : 1) * sizeof *rows);
    if (!rows)
        return PyErr_NoMemory();
    int n = mbd_constraints_dependency(self->cs, row, rows, m);
    if (n < 0) {
        PyMem_Free(rows);
        return raise_status(n, NULL);
    }
    PyObject *list = PyList_New(0);
    for (int i = 0; list && i < n && i < m; i++) {
        PyObject *v = PyLong_FromLong(rows[i]);
        if (!v || PyList_Append(list, v) < 0)
            Py_CLEAR(list);
        Py_XDECREF(v);
    }
    PyMem_Free(rows);
    return list;
}

static PyMethodDef Cons_methods[] = {
    {"add_prescribed", (PyCFunction)(void (*)(void))Cons_add_prescribed,
     METH_VARARGS | METH_KEYWORDS,
     "add_prescribed(dof, fn=None) -> row\n\nPrescribes DOF dof: qd[dof] = u'(t). fn(t) "
     "returns (u, u', u''); None holds the\ncoordinate at zero."},
    {"_add_loop", (PyCFunction)Cons_add_loop, METH_VARARGS, NULL},
    {"add_row", (PyCFunction)(void (*)(void))Cons_add_row, METH_VARARGS | METH_KEYWORDS,
     "add_row(w, w_tilde=0.0, w_bar=0.0) -> row\n\nA constant row: W column w (nv,), w~ and "
     "w_bar (eq 13)."},
    {"set_row", (PyCFunction)(void (*)(void))Cons_set_row, METH_VARARGS | METH_KEYWORDS,
     "set_row(row, w, w_tilde=0.0, w_bar=0.0)\n\nChanges a constant row's values."},
    {"add_row_function", (PyCFunction)Cons_add_row_function, METH_O,
     "add_row_function(fn) -> row\n\nA row evaluated by fn(t, q, qd) -> (w, w_tilde, w_bar) "
     "or (w, w_tilde, w_bar, c),\nc the position-level error."},
    {"set_baumgarte", (PyCFunction)Cons_set_baumgarte, METH_VARARGS,
     "set_baumgarte(alpha, beta)\n\nBaumgarte stabilisation c'' + 2 alpha c' + beta^2 c = 0 "
     "(rates in 1/s)."},
    {"set_rank_tolerance", (PyCFunction)Cons_set_rank_tolerance, METH_O,
     "set_rank_tolerance(tol)\n\nRelative tolerance of the rank test (default 1e-10)."},
    {"prepare", (PyCFunction)Cons_prepare, METH_NOARGS,
     "prepare()\n\nAllocates the solver's storage (and runs the sparse symbolic analysis)."},
    {"solve", (PyCFunction)(void (*)(void))Cons_solve, METH_FASTCALL | METH_KEYWORDS,
     "solve(t, q, qd=None, tau=None, loads=None, out=None) -> (qdd, lam)\n\nSolves eq 14 "
     "for qdd (nv,) and the multipliers lam (m,); t a number or (N,)\nwith q (N, nq) for a "
     "batch; out=(qdd, lam) to write into. Redundant but consistent rows\nwarn "
     "(MbdWarning)."},
    {"evaluate", (PyCFunction)(void (*)(void))Cons_evaluate, METH_FASTCALL | METH_KEYWORDS,
     "evaluate(t, q, qd=None) -> (Wt, velocity_error, position_error)\n\nThe rows at "
     "(t, q, qd): W^T (m, nv), c' = W^T qd + w~ (m,), c (m,)."},
    {"rank", (PyCFunction)Cons_rank, METH_NOARGS,
     "rank() -> (rank, dependent_rows)\n\nAfter a solve: the rank of the rows and the rows "
     "found dependent."},
    {"dependency", (PyCFunction)Cons_dependency, METH_O,
     "dependency(row) -> rows\n\nAfter a solve that found row dependent: the rows of its "
     "dependency (itself first)."},
    {NULL, NULL, 0, NULL}};

static PyGetSetDef Cons_getset[] = {
    {"solver", (getter)Cons_get_solver, (setter)Cons_set_solver,
     "'auto', 'dense' or 'sparse' (AUTO resolved after prepare)", NULL},
    {"row_count", (getter)Cons_get_row_count, NULL, "number of rows m", NULL},
    {"model", (getter)Cons_get_model, NULL, "the model", NULL},
    {NULL, NULL, NULL, NULL, NULL}};

static PySequenceMethods Cons_as_sequence = {.sq_length = (lenfunc)Cons_len};

static PyTypeObject ConsType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "mbd._core.Constraints",
    .tp_basicsize = sizeof(ConsObject),
    .tp_dealloc = (destructor)Cons_dealloc,
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_BASETYPE | Py_TPFLAGS_HAVE_GC,
    .tp_traverse = (traverseproc)Cons_traverse,
    .tp_clear = (inquiry)Cons_clear,
    .tp_doc = "The C core of mbd.Constraints.",
    .tp_methods = Cons_methods,
    .tp_getset = Cons_getset,
    .tp_as_sequence = &Cons_as_sequence,
    .tp_init = (initproc)Cons_init,
    .tp_new = PyType_GenericNew,
};
