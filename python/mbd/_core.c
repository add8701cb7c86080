/*
 * _core.c - the C extension under the mbd package: CPython and numpy C API over libmbd.
 *
 * Every algorithm takes its state arguments as arrays of shape (n,) (one state) or (N, n)
 * (a batch), loops over the batch here in C and writes into out= when given. Contiguous
 * float64 input is used in place; anything else is converted once (numpy's casting rules:
 * safe casts only) and counted in _copies(). A model owns one workspace (mbd_data) and a
 * lock that gives it to one call at a time (model_hold).
 *
 * Library errors raise mbd.Error (status, name, message); library warnings go through the
 * warnings module as mbd.MbdWarning; shape, dtype and type problems in the arguments raise
 * ValueError or TypeError before the library is called.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

#include <math.h>
#include <stddef.h>
#include <string.h>
#include <unistd.h>
#include <time.h>

#include <mbd.h>
#include <mbd_derivatives.h>
#include <mbd_toolkit.h>

static PyObject *Error;          /* mbd.Error */
static PyObject *MbdWarning;     /* mbd.MbdWarning */
static PyObject *StopSimulation; /* raised by a simulation callback to stop the run */
static PyArray_Descr *load_descr;  /* numpy dtype laid out as mbd_load */
static PyObject *load_converter;   /* Python function: sequence of Load -> load array */
static long copies_made;           /* inputs that had to be converted (tests read it) */

/* ---- errors and warnings ----------------------------------------------------------------- */

/* Raises mbd.Error for a negative status; prefix (may be NULL) goes before the message. */
static PyObject *raise_status(int st, const char *prefix)
{
    const char *msg = mbd_last_message();
    PyObject *text = prefix && prefix[0] ? PyUnicode_FromFormat("%s: %s", prefix, msg)
                                         : PyUnicode_FromString(msg);
    if (!text)
        return NULL;
    PyObject *exc = PyObject_CallFunction(Error, "(isO)", st, mbd_status_name(st), text);
    Py_DECREF(text);
    if (exc) {
        PyErr_SetObject(Error, exc);
        Py_DECREF(exc);
    }
    return NULL;
}

/* Issues mbd.MbdWarning with the last message; -1 if the warning was turned into an error. */
static int warn_status(const char *prefix)
{
    const char *msg = mbd_last_message();
    if (prefix && prefix[0]) {
        PyObject *text = PyUnicode_FromFormat("%s: %s", prefix, msg);
        if (!text)
            return -1;
        const char *u = PyUnicode_AsUTF8(text);
        int rc = u ? PyErr_WarnEx(MbdWarning, u, 1) : -1;
        Py_DECREF(text);
        return rc;
    }
    return PyErr_WarnEx(MbdWarning, msg[0] ? msg : "libmbd warning", 1);
}

/* Collects the outcome of the calls of one batch: the first error stops the loop; the first
 * warning is remembered and issued once at the end. */
typedef struct outcome {
    int python_error;     /* a Python exception is set (the workspace was not available) */
    int error;            /* negative status of the failed call, or 0 */
    npy_intp warn_at;     /* state of the first warning, -1 if none */
    char warn_msg[512];
} outcome;

static void outcome_init(outcome *o)
{
    o->python_error = 0;
    o->error = 0;
    o->warn_at = -1;
    o->warn_msg[0] = '\0';
}

/* Returns nonzero when the loop must stop (an error). */
static int outcome_add(outcome *o, int st, npy_intp k)
{
    if (st < 0) {
        o->error = st;
        o->warn_at = k;  /* reused as the failing state for the message */
        return 1;
    }
    if (st > 0 && o->warn_at < 0) {
        o->warn_at = k;
        snprintf(o->warn_msg, sizeof o->warn_msg, "%s", mbd_last_message());
    }
    return 0;
}

/* Raises or warns as the outcome says; 0 if the call is a success (possibly with a warning). */
static int outcome_finish(const outcome *o, int batched)
{
    char prefix[64] = "";
    if (o->python_error)
        return -1;
    if (o->error < 0) {
        if (batched)
            snprintf(prefix, sizeof prefix, "state %ld", (long)o->warn_at);
        raise_status(o->error, prefix);
        return -1;
    }
    if (o->warn_at >= 0) {
        PyObject *text = batched ? PyUnicode_FromFormat("state %ld: %s", (long)o->warn_at,
                                                        o->warn_msg)
                                 : PyUnicode_FromString(o->warn_msg);
        if (!text)
            return -1;
        const char *u = PyUnicode_AsUTF8(text);
        int rc = u ? PyErr_WarnEx(MbdWarning, u, 1) : -1;
        Py_DECREF(text);
        return rc;
    }
    return 0;
}

/* ---- argument parsing (vectorcall: positional then keywords) ------------------------------ */

/* The interned strs of a parameter list, made on first use and kept for the life of the
 * process; found by the address of the list (each method has its own static one). NULL
 * when the table is full or interning failed: the caller compares the text instead. */
static PyObject *const *interned_names(const char *const *names, int n)
{
    static struct {
        const char *const *names;
        PyObject *str[8];
    } table[32];
    static int count;
    for (int i = 0; i < count; i++)
        if (table[i].names == names)
            return table[i].str;
    if (count == (int)(sizeof table / sizeof table[0]) || n > 8)
        return NULL;
    for (int i = 0; i < n; i++) {
        table[count].str[i] = PyUnicode_InternFromString(names[i]);   /* kept */
        if (!table[count].str[i]) {
            PyErr_Clear();
            for (int j = 0; j < i; j++)
                Py_DECREF(table[count].str[j]);
            return NULL;
        }
    }
    table[count].names = names;
    return table[count++].str;
}

/* Fills vals[0..n) from the positional arguments, then the keywords; None counts as absent.
 * The first nreq parameters are required. */
/* The parameters after the first npos are keyword-only. */
static int parse_args_pos(const char *fname, PyObject *const *args, Py_ssize_t nargs,
                          PyObject *kwnames, const char *const *names, int n, int npos,
                          int nreq, PyObject **vals)
{
    if (nargs > npos) {
        PyErr_Format(PyExc_TypeError, "%s() takes at most %d positional arguments (%zd given)",
                     fname, npos, nargs);
        return -1;
    }
    for (int i = 0; i < n; i++)
        vals[i] = i < nargs ? args[i] : NULL;
    if (kwnames) {
        PyObject *const *keys = interned_names(names, n);
        const Py_ssize_t nk = PyTuple_GET_SIZE(kwnames);
        for (Py_ssize_t j = 0; j < nk; j++) {
            PyObject *key = PyTuple_GET_ITEM(kwnames, j);
            int found = -1;
            /* keyword names are interned: a pointer comparison finds them */
            for (int i = 0; keys && i < n && found < 0; i++)
                if (keys[i] == key)
                    found = i;
            for (int i = 0; i < n && found < 0; i++)
                if (PyUnicode_CompareWithASCIIString(key, names[i]) == 0)
                    found = i;
            if (found < 0) {
                PyErr_Format(PyExc_TypeError, "%s() got an unexpected keyword argument '%U'",
                             fname, key);
                return -1;
            }
            if (found < nargs) {
                PyErr_Format(PyExc_TypeError, "%s() got multiple values for argument '%s'",
                             fname, names[found]);
                return -1;
            }
            vals[found] = args[nargs + j];
        }
    }
    for (int i = 0; i < n; i++)
        if (vals[i] == Py_None)
            vals[i] = NULL;
    for (int i = 0; i < nreq; i++)
        if (!vals[i]) {
            PyErr_Format(PyExc_TypeError, "%s() missing required argument '%s'", fname,
                         names[i]);
            return -1;
        }
    return 0;
}

#define parse_args(fname, args, nargs, kwnames, names, n, nreq, vals)                         \
    parse_args_pos(fname, args, nargs, kwnames, names, n, n, nreq, vals)

/* ---- array inputs ------------------------------------------------------------------------- */

/* One vector argument: shape (len,) shared by every state, or (N, len) one row per state. */
typedef struct vin {
    PyArrayObject *arr;   /* owned reference, NULL when the argument was absent */
    const double *p;      /* first element, NULL when absent */
    npy_intp n;           /* rows: 1 for a single vector */
    npy_intp stride;      /* doubles from one state's row to the next: 0 when shared */
    int batched;
    const char *name;
} vin;

static void vin_release(vin *v)
{
    Py_CLEAR(v->arr);
}

/* The array as float64, C order, aligned, native byte order: itself when it already is. */
static PyArrayObject *as_doubles(PyObject *obj, const char *name)
{
    if (PyArray_Check(obj)) {
        PyArrayObject *a = (PyArrayObject *)obj;
        if (PyArray_TYPE(a) == NPY_DOUBLE && PyArray_ISCARRAY_RO(a) && PyArray_ISNOTSWAPPED(a)) {
            Py_INCREF(a);
            return a;
        }
    }
    PyArrayObject *a = (PyArrayObject *)PyArray_FROMANY(obj, NPY_DOUBLE, 0, 0,
                                                         NPY_ARRAY_CARRAY_RO);
    if (!a) {
        if (PyErr_ExceptionMatches(PyExc_TypeError) || PyErr_ExceptionMatches(PyExc_ValueError)) {
            PyObject *type, *value, *tb;
            PyErr_Fetch(&type, &value, &tb);
            PyErr_NormalizeException(&type, &value, &tb);
            PyErr_Format(type, "%s: %S", name, value);
            Py_XDECREF(type);
            Py_XDECREF(value);
            Py_XDECREF(tb);
        }
        return NULL;
    }
    copies_made++;
    return a;
}

static int vin_get(PyObject *obj, npy_intp len, const char *name, const char *lenname,
                   int required, vin *v)
{
    v->arr = NULL;
    v->p = NULL;
    v->n = 1;
    v->stride = 0;
    v->batched = 0;
    v->name = name;
    if (!obj) {
        if (required) {
            PyErr_Format(PyExc_TypeError, "%s is required", name);
            return -1;
        }
        return 0;
    }
    PyArrayObject *a = as_doubles(obj, name);
    if (!a)
        return -1;
    const int nd = PyArray_NDIM(a);
    const npy_intp *dims = PyArray_DIMS(a);
    if (nd == 1 && dims[0] == len) {
        v->n = 1;
    } else if (nd == 2 && dims[1] == len) {
        v->n = dims[0];
        v->stride = len;
        v->batched = 1;
    } else {
        PyObject *shape = PyObject_GetAttrString((PyObject *)a, "shape");
        if (shape)
            PyErr_Format(PyExc_ValueError,
                         "%s must have shape (%s,) or (N, %s) with %s = %ld; got shape %S", name,
                         lenname, lenname, lenname, (long)len, shape);
        Py_XDECREF(shape);
        Py_DECREF(a);
        return -1;
    }
    v->arr = a;
    v->p = (const double *)PyArray_DATA(a);
    return 0;
}

/* Row k of an input (NULL stays NULL). */
static inline const double *vin_row(const vin *v, npy_intp k)
{
    return v->p ? v->p + k * v->stride : NULL;
}

/* The batch size of a call: every batched input must agree. *batched is whether any is. */
static int batch_size(vin *const *v, int n, npy_intp *N, int *batched)
{
    *N = 1;
    *batched = 0;
    const char *first = NULL;
    for (int i = 0; i < n; i++) {
        if (!v[i]->batched)
            continue;
        if (!*batched) {
            *N = v[i]->n;
            *batched = 1;
            first = v[i]->name;
        } else if (v[i]->n != *N) {
            PyErr_Format(PyExc_ValueError, "%s has %ld states but %s has %ld", first, (long)*N,
                         v[i]->name, (long)v[i]->n);
            return -1;
        }
    }
    return 0;
}

/* ---- loads ---------------------------------------------------------------------------------- */

typedef struct lin {
    PyArrayObject *arr;
    const mbd_load *p;
    int count;            /* loads per state */
    npy_intp n;           /* rows: 1 when shared */
    npy_intp stride;      /* loads from one state's row to the next */
    int batched;
    const char *name;
} lin;

static void lin_release(lin *l)
{
    Py_CLEAR(l->arr);
}

/* A load array (mbd.load_dtype) of shape (nloads,) or (N, nloads), or a sequence of Load. */
static int lin_get(PyObject *obj, PyObject *model, lin *l)
{
    l->arr = NULL;
    l->p = NULL;
    l->count = 0;
    l->n = 1;
    l->stride = 0;
    l->batched = 0;
    l->name = "loads";
    if (!obj)
        return 0;
    PyObject *conv;
    if (PyArray_Check(obj)) {
        Py_INCREF(obj);
        conv = obj;
    } else {
        if (!load_converter) {
            PyErr_SetString(PyExc_TypeError, "loads must be an array of mbd.load_dtype");
            return -1;
        }
        conv = PyObject_CallFunctionObjArgs(load_converter, obj, model ? model : Py_None, NULL);
        if (!conv)
            return -1;
    }
    if (!PyArray_Check(conv) || !PyArray_EquivTypes(PyArray_DESCR((PyArrayObject *)conv),
                                                     load_descr)) {
        Py_DECREF(conv);
        PyErr_SetString(PyExc_TypeError,
                        "loads must be a sequence of mbd.Load or an array of mbd.load_dtype");
        return -1;
    }
    PyArrayObject *a = (PyArrayObject *)conv;
    if (!PyArray_ISCARRAY_RO(a)) {
        Py_INCREF(load_descr);
        PyArrayObject *c = (PyArrayObject *)PyArray_FromArray(a, load_descr, NPY_ARRAY_CARRAY_RO);
        Py_DECREF(a);
        if (!c)
            return -1;
        a = c;
        copies_made++;
    }
    const int nd = PyArray_NDIM(a);
    if (nd == 1) {
        l->count = (int)PyArray_DIM(a, 0);
    } else if (nd == 2) {
        l->n = PyArray_DIM(a, 0);
        l->count = (int)PyArray_DIM(a, 1);
        l->stride = l->count;
        l->batched = 1;
    } else {
        Py_DECREF(a);
        PyErr_SetString(PyExc_ValueError, "loads must have shape (nloads,) or (N, nloads)");
        return -1;
    }
    l->arr = a;
    l->p = l->count > 0 ? (const mbd_load *)PyArray_DATA(a) : NULL;
    return 0;
}

static inline const mbd_load *lin_row(const lin *l, npy_intp k)
{
    return l->p ? l->p + k * l->stride : NULL;
}

/* Merges the loads' batch size into a call's. */
static int batch_merge_loads(const lin *l, npy_intp *N, int *batched)
{
    if (!l->batched)
        return 0;
    if (*batched && l->n != *N) {
        PyErr_Format(PyExc_ValueError, "the state arrays have %ld states but loads has %ld",
                     (long)*N, (long)l->n);
        return -1;
    }
    *N = l->n;
    *batched = 1;
    return 0;
}

/* ---- outputs -------------------------------------------------------------------------------- */

static int ranges_overlap(PyArrayObject *a, const void *p, size_t bytes)
{
    if (!p || bytes == 0)
        return 0;
    const char *a0 = PyArray_BYTES(a);
    const char *a1 = a0 + PyArray_NBYTES(a);
    const char *b0 = (const char *)p, *b1 = b0 + bytes;
    return a0 < b1 && b0 < a1;
}

/* The output array: a new one of shape (N,) + inner (or inner alone for a single state),
 * or `out` when it has exactly that shape, float64, C order and is writeable. */
static PyArrayObject *out_get(PyObject *out, int batched, npy_intp N, int ninner,
                              const npy_intp *inner, const char *name)
{
    npy_intp dims[4];
    int nd = 0;
    if (batched)
        dims[nd++] = N;
    for (int i = 0; i < ninner; i++)
        dims[nd++] = inner[i];
    if (!out)
        return (PyArrayObject *)PyArray_SimpleNew(nd, dims, NPY_DOUBLE);
    if (!PyArray_Check(out)) {
        PyErr_Format(PyExc_TypeError, "%s must be a numpy array", name);
        return NULL;
    }
    PyArrayObject *a = (PyArrayObject *)out;
    if (PyArray_TYPE(a) != NPY_DOUBLE || !PyArray_ISNOTSWAPPED(a)) {
        PyErr_Format(PyExc_TypeError, "%s must have dtype float64", name);
        return NULL;
    }
    if (!PyArray_ISCARRAY(a)) {
        PyErr_Format(PyExc_ValueError, "%s must be C-contiguous, aligned and writeable", name);
        return NULL;
    }
    int same = PyArray_NDIM(a) == nd;
    for (int i = 0; same && i < nd; i++)
        same = PyArray_DIM(a, i) == dims[i];
    if (!same) {
        PyObject *want = PyTuple_New(nd);
        if (!want)
            return NULL;
        for (int i = 0; i < nd; i++)
            PyTuple_SET_ITEM(want, i, PyLong_FromSsize_t(dims[i]));
        PyObject *shape = PyObject_GetAttrString(out, "shape");
        if (shape)
            PyErr_Format(PyExc_ValueError, "%s must have shape %S; got %S", name, want, shape);
        Py_DECREF(want);
        Py_XDECREF(shape);
        return NULL;
    }
    Py_INCREF(a);
    return a;
}

/* ValueError if out shares memory with one of the inputs (the calls read while writing). */
static int out_check_overlap(PyArrayObject *out, vin *const *v, int n, const lin *l)
{
    for (int i = 0; i < n; i++)
        if (v[i]->arr && ranges_overlap(out, v[i]->p, (size_t)PyArray_NBYTES(v[i]->arr))) {
            PyErr_Format(PyExc_ValueError, "out must not share memory with %s", v[i]->name);
            return -1;
        }
    if (l && l->arr && ranges_overlap(out, l->p, (size_t)PyArray_NBYTES(l->arr))) {
        PyErr_SetString(PyExc_ValueError, "out must not share memory with loads");
        return -1;
    }
    return 0;
}

/* ---- small conversions ---------------------------------------------------------------------- */

static int get_double(PyObject *obj, const char *name, double *x)
{
    double v = PyFloat_AsDouble(obj);
    if (v == -1.0 && PyErr_Occurred()) {
        PyErr_Format(PyExc_TypeError, "%s must be a number", name);
        return -1;
    }
    *x = v;
    return 0;
}

static int get_int(PyObject *obj, const char *name, int *x)
{
    if (!PyLong_Check(obj) && !PyIndex_Check(obj)) {
        PyErr_Format(PyExc_TypeError, "%s must be an integer", name);
        return -1;
    }
    long v = PyLong_AsLong(obj);
    if (v == -1 && PyErr_Occurred())
        return -1;
    if (v < -2147483647L || v > 2147483647L) {
        PyErr_Format(PyExc_OverflowError, "%s is out of range", name);
        return -1;
    }
    *x = (int)v;
    return 0;
}

/* A fixed-size vector of n doubles (any array-like of that many numbers). */
static int get_fixed(PyObject *obj, int n, const char *name, double *x)
{
    PyArrayObject *a = as_doubles(obj, name);
    if (!a)
        return -1;
    if (PyArray_SIZE(a) != n || (PyArray_NDIM(a) != 1 && !(n == 9 && PyArray_NDIM(a) == 2))) {
        PyErr_Format(PyExc_ValueError, "%s must have %d elements", name, n);
        Py_DECREF(a);
        return -1;
    }
    memcpy(x, PyArray_DATA(a), (size_t)n * sizeof *x);
    Py_DECREF(a);
    return 0;
}

/* axes: "world" / "body" or 0 / 1 */
static int get_axes(PyObject *obj, mbd_axes *axes)
{
    if (!obj) {
        *axes = MBD_AXES_WORLD;
        return 0;
    }
    if (PyUnicode_Check(obj)) {
        if (PyUnicode_CompareWithASCIIString(obj, "world") == 0) {
            *axes = MBD_AXES_WORLD;
            return 0;
        }
        if (PyUnicode_CompareWithASCIIString(obj, "body") == 0) {
            *axes = MBD_AXES_BODY;
            return 0;
        }
    } else if (PyLong_Check(obj)) {
        long v = PyLong_AsLong(obj);
        if (v == MBD_AXES_WORLD || v == MBD_AXES_BODY) {
            *axes = (mbd_axes)v;
            return 0;
        }
        if (PyErr_Occurred())
            return -1;
    }
    PyErr_SetString(PyExc_ValueError, "axes must be 'world' or 'body'");
    return -1;
}

static PyObject *new_vector(int n, const double *x)
{
    npy_intp dim = n;
    PyArrayObject *a = (PyArrayObject *)PyArray_SimpleNew(1, &dim, NPY_DOUBLE);
    if (a && n > 0)
        memcpy(PyArray_DATA(a), x, (size_t)n * sizeof *x);
    return (PyObject *)a;
}

static PyObject *new_matrix(int r, int c, const double *x)
{
    npy_intp dims[2] = {r, c};
    PyArrayObject *a = (PyArrayObject *)PyArray_SimpleNew(2, dims, NPY_DOUBLE);
    if (a && r * c > 0)
        memcpy(PyArray_DATA(a), x, (size_t)(r * c) * sizeof *x);
    return (PyObject *)a;
}

/* ---- the Model type ------------------------------------------------------------------------- */

typedef struct ModelObject {
    PyObject_HEAD
    mbd_model *m;
    mbd_data *d;        /* created on the first algorithm call after finalising */
    int finalized;
    PyThread_type_lock lock;   /* held by the call that uses the workspace */
    unsigned long owner;       /* thread ident of its holder, 0 when free */
    int nq, nv, nbody;
    mbd_data **pool;    /* workspaces of the threads of a batch: pool[0] is d */
    int npool;
    mbd_pool *workers;  /* the threads of batches with threads > 1, kept between calls */
    long workers_pid;   /* the process that started them (a fork's child has none) */
} ModelObject;

static PyTypeObject ModelType;

static PyObject *Model_new(PyTypeObject *type, PyObject *args, PyObject *kw)
{
    (void)args;
    (void)kw;
    ModelObject *self = (ModelObject *)type->tp_alloc(type, 0);
    if (!self)
        return NULL;
    self->m = mbd_model_create();
    self->lock = PyThread_allocate_lock();
    if (!self->m || !self->lock) {
        Py_DECREF(self);
        return PyErr_NoMemory();
    }
    return (PyObject *)self;
}

static void Model_dealloc(ModelObject *self)
{
    if (self->lock)
        PyThread_free_lock(self->lock);
    for (int i = 1; i < self->npool; i++)
        mbd_data_free(self->pool[i]);
    PyMem_Free(self->pool);
    mbd_pool_free(self->workers);
    mbd_data_free(self->d);
    mbd_model_free(self->m);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static void model_refresh_sizes(ModelObject *self)
{
    self->nq = mbd_model_nq(self->m);
    self->nv = mbd_model_nv(self->m);
    self->nbody = mbd_model_body_count(self->m);
}

/* The workspace, created on first use; MBD_ERR_MISUSE before finalize(). */
static mbd_data *model_data(ModelObject *self)
{
    if (self->d)
        return self->d;
    if (!self->finalized) {
        PyObject *exc = PyObject_CallFunction(Error, "(iss)", MBD_ERR_MISUSE,
                                              mbd_status_name(MBD_ERR_MISUSE),
                                              "the model is not finalised: call finalize() "
                                              "after adding the bodies");
        if (exc) {
            PyErr_SetObject(Error, exc);
            Py_DECREF(exc);
        }
        return NULL;
    }
    self->d = mbd_data_create(self->m);
    if (!self->d)
        raise_status(MBD_ERR_NOMEM, "creating the workspace");
    return self->d;
}

/* The workspace is used by one call at a time. A call takes it with the GIL held and,
 * for a batch, lets the GIL go while the C loop runs, so that other threads (with other
 * models) go on; a thread that finds it taken waits without the GIL. The thread that holds
 * it cannot take it again: that is a Python callback inside a constraint solve calling the
 * same model, and it gets a RuntimeError instead of a corrupted solve. */
typedef struct held {
    ModelObject *model;
    PyThreadState *saved;   /* non-NULL while the GIL is released */
} held;

/* Batches at least this long run without the GIL. */
enum { GIL_RELEASE_MIN_STATES = 16 };

static int model_hold(ModelObject *self, int release_gil, held *h)
{
    const unsigned long me = PyThread_get_thread_ident();
    h->model = self;
    h->saved = NULL;
    if (self->owner == me) {
        PyErr_SetString(PyExc_RuntimeError,
                        "the model's workspace is in use by a constraint solve in this "
                        "thread (a callback cannot run the same model's algorithms; use a "
                        "second model)");
        return -1;
    }
    if (!PyThread_acquire_lock(self->lock, NOWAIT_LOCK)) {
        Py_BEGIN_ALLOW_THREADS
        PyThread_acquire_lock(self->lock, WAIT_LOCK);
        Py_END_ALLOW_THREADS
    }
    self->owner = me;
    if (release_gil)
        h->saved = PyEval_SaveThread();
    return 0;
}

static void model_release(held *h)
{
    if (h->saved)
        PyEval_RestoreThread(h->saved);
    h->saved = NULL;
    h->model->owner = 0;
    PyThread_release_lock(h->model->lock);
}

/* Takes the workspace for a loop over n states (the GIL released for a long batch):
 * returns n, or 0 with the Python error recorded in the outcome. */
static npy_intp outcome_hold(outcome *o, ModelObject *self, int batched, npy_intp n, held *h)
{
    if (model_hold(self, batched && n >= GIL_RELEASE_MIN_STATES, h) < 0) {
        o->python_error = 1;
        h->model = NULL;
        return 0;
    }
    return n;
}

static void outcome_release(held *h)
{
    if (h->model)
        model_release(h);
}

static int model_mutable(ModelObject *self)
{
    if (self->finalized) {
        PyObject *exc = PyObject_CallFunction(Error, "(iss)", MBD_ERR_MISUSE,
                                              mbd_status_name(MBD_ERR_MISUSE),
                                              "the model is finalised and read-only");
        if (exc) {
            PyErr_SetObject(Error, exc);
            Py_DECREF(exc);
        }
        return -1;
    }
    return 0;
}

/* A body argument: an id (int) or a name (str). */
static int get_body(ModelObject *self, PyObject *obj, const char *name, int *body)
{
    if (!obj) {
        PyErr_Format(PyExc_TypeError, "%s is required", name);
        return -1;
    }
    if (PyUnicode_Check(obj)) {
        const char *s = PyUnicode_AsUTF8(obj);
        if (!s)
            return -1;
        int id = mbd_model_find_body(self->m, s);
        if (id < 0) {
            PyErr_Format(PyExc_KeyError, "no body named '%s'", s);
            return -1;
        }
        *body = id;
        return 0;
    }
    return get_int(obj, name, body);
}

/* -- building -- */

static PyObject *Model_set_gravity(ModelObject *self, PyObject *arg)
{
    double g[3];
    if (model_mutable(self) || get_fixed(arg, 3, "gravity", g))
        return NULL;
    int st = mbd_model_set_gravity(self->m, g);
    if (st < 0)
        return raise_status(st, NULL);
    Py_RETURN_NONE;
}

static PyObject *Model_set_strict(ModelObject *self, PyObject *arg)
{
    int on = PyObject_IsTrue(arg);
    if (on < 0)
        return NULL;
    int st = mbd_model_set_strict(self->m, on);
    if (st < 0)
        return raise_status(st, NULL);
    Py_RETURN_NONE;
}

/* _add_body(name, joint_name, parent, joint, axis, pitch, pos, tait_bryan, mass, com,
 *           inertia, has_limits, lower, upper, effort, velocity, damping, friction) */
static PyObject *Model_add_body(ModelObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 18) {
        PyErr_SetString(PyExc_TypeError, "_add_body takes 18 arguments");
        return NULL;
    }
    if (model_mutable(self))
        return NULL;
    mbd_body_def d = mbd_body_default();
    const char *name = NULL, *jname = NULL;
    if (args[0] != Py_None && !(name = PyUnicode_AsUTF8(args[0])))
        return NULL;
    if (args[1] != Py_None && !(jname = PyUnicode_AsUTF8(args[1])))
        return NULL;
    d.name = name;
    d.joint_name = jname;
    int joint;
    if (get_int(args[2], "parent", &d.parent) || get_int(args[3], "joint", &joint) ||
        get_fixed(args[4], 3, "axis", d.axis) || get_double(args[5], "pitch", &d.pitch) ||
        get_fixed(args[6], 3, "pos", d.pos) || get_fixed(args[7], 3, "tait_bryan", d.tait_bryan) ||
        get_double(args[8], "mass", &d.mass) || get_fixed(args[9], 3, "com", d.com) ||
        get_fixed(args[10], 9, "inertia", d.inertia))
        return NULL;
    d.joint = (mbd_joint_type)joint;
    int lim = PyObject_IsTrue(args[11]);
    if (lim < 0)
        return NULL;
    d.has_limits = lim;
    if (get_double(args[12], "lower", &d.lower) || get_double(args[13], "upper", &d.upper) ||
        get_double(args[14], "effort", &d.effort) ||
        get_double(args[15], "velocity", &d.velocity) ||
        get_double(args[16], "damping", &d.damping) ||
        get_double(args[17], "friction", &d.friction))
        return NULL;
    int id = -1;
    int st = mbd_model_add_body(self->m, &d, &id);
    if (st < 0)
        return raise_status(st, NULL);
    model_refresh_sizes(self);
    /* stack level 2: the user's call of mbd.Model.add_body, not the wrapper */
    if (st > 0 && PyErr_WarnEx(MbdWarning, mbd_last_message(), 2) < 0)
        return NULL;
    return PyLong_FromLong(id);
}

static PyObject *Model_finalize(ModelObject *self, PyObject *unused)
{
    (void)unused;
    if (self->finalized)
        Py_RETURN_NONE;
    int st = mbd_model_finalize(self->m);
    if (st < 0)
        return raise_status(st, NULL);
    self->finalized = 1;
    model_refresh_sizes(self);
    if (st > 0 && warn_status(NULL) < 0)
        return NULL;
    Py_RETURN_NONE;
}

/* _load_urdf(source, is_string, floating_base, merge_fixed, strict): replaces this (empty)
 * object's model with the loaded one; returns the status (0 or MBD_WARNING). */
static PyObject *Model_load_urdf(ModelObject *self, PyObject *args)
{
    PyObject *src;
    int is_string, floating, merge, strict;
    if (!PyArg_ParseTuple(args, "Opppp", &src, &is_string, &floating, &merge, &strict))
        return NULL;
    if (model_mutable(self))
        return NULL;
    if (self->nbody > 0) {
        PyErr_SetString(PyExc_ValueError, "_load_urdf needs an empty model");
        return NULL;
    }
    mbd_urdf_options o = mbd_urdf_default_options();
    o.floating_base = floating;
    o.merge_fixed = merge;
    o.strict = strict;
    mbd_model *m = NULL;
    int st;
    if (is_string) {
        Py_buffer view;
        PyObject *bytes = NULL;
        if (PyUnicode_Check(src)) {
            bytes = PyUnicode_AsUTF8String(src);
            if (!bytes)
                return NULL;
            src = bytes;
        }
        if (PyObject_GetBuffer(src, &view, PyBUF_SIMPLE) < 0) {
            Py_XDECREF(bytes);
            return NULL;
        }
        st = mbd_urdf_load_string((const char *)view.buf, (size_t)view.len, &o, &m);
        PyBuffer_Release(&view);
        Py_XDECREF(bytes);
    } else {
        PyObject *path = NULL;
        if (!PyUnicode_FSConverter(src, &path))
            return NULL;
        st = mbd_urdf_load_file(PyBytes_AS_STRING(path), &o, &m);
        Py_DECREF(path);
    }
    if (st < 0)
        return raise_status(st, NULL);
    mbd_model_free(self->m);
    self->m = m;
    self->finalized = 1;
    model_refresh_sizes(self);
    return PyLong_FromLong(st);
}

/* -- queries -- */

static PyObject *Model_get_nq(ModelObject *self, void *c)
{
    (void)c;
    return PyLong_FromLong(self->nq);
}
static PyObject *Model_get_nv(ModelObject *self, void *c)
{
    (void)c;
    return PyLong_FromLong(self->nv);
}
static PyObject *Model_get_nbody(ModelObject *self, void *c)
{
    (void)c;
    return PyLong_FromLong(self->nbody);
}
static PyObject *Model_get_finalized(ModelObject *self, void *c)
{
    (void)c;
    return PyBool_FromLong(self->finalized);
}
static PyObject *Model_get_total_mass(ModelObject *self, void *c)
{
    (void)c;
    return PyFloat_FromDouble(mbd_model_total_mass(self->m));
}
static PyObject *Model_get_gravity(ModelObject *self, void *c)
{
    (void)c;
    double g[3];
    mbd_model_gravity(self->m, g);
    return new_vector(3, g);
}
static PyObject *Model_get_warning_text(ModelObject *self, void *c)
{
    (void)c;
    return PyUnicode_FromString(mbd_model_warnings(self->m));
}

static PyObject *names_tuple(ModelObject *self, int n, const char *(*get)(const mbd_model *, int))
{
    if (!self->finalized)
        return PyTuple_New(0);
    PyObject *t = PyTuple_New(n);
    if (!t)
        return NULL;
    for (int i = 0; i < n; i++) {
        const char *s = get(self->m, i);
        PyObject *u = PyUnicode_FromString(s ? s : "");
        if (!u) {
            Py_DECREF(t);
            return NULL;
        }
        PyTuple_SET_ITEM(t, i, u);
    }
    return t;
}
static PyObject *Model_get_dof_names(ModelObject *self, void *c)
{
    (void)c;
    return names_tuple(self, self->nv, mbd_model_dof_name);
}
static PyObject *Model_get_q_names(ModelObject *self, void *c)
{
    (void)c;
    return names_tuple(self, self->nq, mbd_model_q_name);
}

static PyObject *Model_find_body(ModelObject *self, PyObject *arg)
{
    const char *s = PyUnicode_Check(arg) ? PyUnicode_AsUTF8(arg) : NULL;
    if (!s) {
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_TypeError, "find_body() takes a body name (str)");
        return NULL;
    }
    return PyLong_FromLong(mbd_model_find_body(self->m, s));
}

static PyObject *vec3_tuple(const double *x, int n)
{
    PyObject *t = PyTuple_New(n);
    if (!t)
        return NULL;
    for (int i = 0; i < n; i++) {
        PyObject *f = PyFloat_FromDouble(x[i]);
        if (!f) {
            Py_DECREF(t);
            return NULL;
        }
        PyTuple_SET_ITEM(t, i, f);
    }
    return t;
}

/* _body_def(id) -> (name, joint_name, parent, joint, axis, pitch, pos, tait_bryan, mass,
 *                   com, inertia, has_limits, lower, upper, effort, velocity, damping,
 *                   friction, dof_address, dof_count, q_address) */
static PyObject *Model_body_def(ModelObject *self, PyObject *arg)
{
    int id;
    if (get_body(self, arg, "body", &id))
        return NULL;
    mbd_body_def d;
    int st = mbd_body_def_get(self->m, id, &d);
    if (st < 0)
        return raise_status(st, NULL);
    return Py_BuildValue("(zziiNdNNdNNiddddddiii)", d.name, d.joint_name, d.parent,
                         (int)d.joint, vec3_tuple(d.axis, 3), d.pitch, vec3_tuple(d.pos, 3),
                         vec3_tuple(d.tait_bryan, 3), d.mass, vec3_tuple(d.com, 3),
                         new_matrix(3, 3, d.inertia), d.has_limits, d.lower, d.upper,
                         d.effort, d.velocity, d.damping, d.friction,
                         mbd_body_dof_address(self->m, id), mbd_body_dof_count(self->m, id),
                         mbd_body_q_address(self->m, id));
}

/* -- configurations -- */

static PyObject *Model_neutral_configuration(ModelObject *self, PyObject *unused)
{
    (void)unused;
    if (!model_data(self))
        return NULL;
    npy_intp dim = self->nq;
    PyArrayObject *q = (PyArrayObject *)PyArray_SimpleNew(1, &dim, NPY_DOUBLE);
    if (!q)
        return NULL;
    int st = mbd_neutral_configuration(self->m, (double *)PyArray_DATA(q));
    if (st < 0) {
        Py_DECREF(q);
        return raise_status(st, NULL);
    }
    return (PyObject *)q;
}

/* Shared by integrate_configuration (q, v -> q) and configuration_difference (q0, q1 -> v). */
static PyObject *config_pair(ModelObject *self, PyObject *const *args, Py_ssize_t nargs,
                             PyObject *kwnames, int integrate)
{
    static const char *const n_int[] = {"q", "v", "dt", "out"};
    static const char *const n_dif[] = {"q0", "q1", "dt", "out"};
    const char *const *names = integrate ? n_int : n_dif;
    PyObject *a[4];
    if (parse_args(integrate ? "integrate_configuration" : "configuration_difference", args,
                   nargs, kwnames, names, 4, 3, a))
        return NULL;
    if (!model_data(self))
        return NULL;
    double dt;
    if (get_double(a[2], "dt", &dt))
        return NULL;
    vin x, y;
    PyArrayObject *out = NULL;
    if (vin_get(a[0], self->nq, names[0], "nq", 1, &x))
        return NULL;
    if (vin_get(a[1], integrate ? self->nv : self->nq, names[1], integrate ? "nv" : "nq", 1,
                &y)) {
        vin_release(&x);
        return NULL;
    }
    vin *all[2] = {&x, &y};
    npy_intp N;
    int batched;
    npy_intp inner = integrate ? self->nq : self->nv;
    if (batch_size(all, 2, &N, &batched) ||
        !(out = out_get(a[3], batched, N, 1, &inner, "out")) ||
        (a[3] && out_check_overlap(out, all, 2, NULL)))
        goto fail;
    double *o = (double *)PyArray_DATA(out);
    outcome oc;
    outcome_init(&oc);
    held hold;
    const npy_intp n_run = outcome_hold(&oc, self, batched, N, &hold);
    for (npy_intp k = 0; k < n_run; k++) {
        int st = integrate
                     ? mbd_integrate_configuration(self->m, vin_row(&x, k), vin_row(&y, k), dt,
                                                   o + k * inner)
                     : mbd_configuration_difference(self->m, vin_row(&x, k), vin_row(&y, k), dt,
                                                    o + k * inner);
        if (outcome_add(&oc, st, k))
            break;
    }
    outcome_release(&hold);
    vin_release(&x);
    vin_release(&y);
    if (outcome_finish(&oc, batched)) {
        Py_DECREF(out);
        return NULL;
    }
    return (PyObject *)out;
fail:
    vin_release(&x);
    vin_release(&y);
    Py_XDECREF(out);
    return NULL;
}

static PyObject *Model_integrate_configuration(ModelObject *self, PyObject *const *args,
                                               Py_ssize_t nargs, PyObject *kwnames)
{
    return config_pair(self, args, nargs, kwnames, 1);
}
static PyObject *Model_configuration_difference(ModelObject *self, PyObject *const *args,
                                                Py_ssize_t nargs, PyObject *kwnames)
{
    return config_pair(self, args, nargs, kwnames, 0);
}

/* -- the algorithms over states (q, qd, qdd or tau, loads) -- */

/* The state inputs of one call and their batch size. */
typedef struct state_args {
    vin q, qd, x;   /* x: qdd or tau */
    lin loads;
    npy_intp N;
    int batched;
} state_args;

static void state_release(state_args *s)
{
    vin_release(&s->q);
    vin_release(&s->qd);
    vin_release(&s->x);
    lin_release(&s->loads);
}

/* Reads q (required), qd and x (optional; x_name NULL: not taken) and loads (when
 * take_loads), and checks that their batch sizes agree. */
static int state_get(ModelObject *self, PyObject *q, PyObject *qd, PyObject *x,
                     const char *x_name, PyObject *loads, int take_loads, state_args *s)
{
    memset(s, 0, sizeof *s);
    if (vin_get(q, self->nq, "q", "nq", 1, &s->q) ||
        vin_get(qd, self->nv, "qd", "nv", 0, &s->qd) ||
        (x_name && vin_get(x, self->nv, x_name, "nv", 0, &s->x)) ||
        (take_loads && lin_get(loads, (PyObject *)self, &s->loads)))
        goto fail;
    vin *all[3] = {&s->q, &s->qd, &s->x};
    if (batch_size(all, 3, &s->N, &s->batched) || batch_merge_loads(&s->loads, &s->N, &s->batched))
        goto fail;
    return 0;
fail:
    state_release(s);
    return -1;
}

static int state_overlap(PyArrayObject *out, state_args *s)
{
    vin *all[3] = {&s->q, &s->qd, &s->x};
    return out_check_overlap(out, all, 3, &s->loads);
}

/* ---- batches through the library's mbd_*_batch functions ---------------------------------- */

enum batch_kind { BK_ID, BK_BIAS, BK_MASS, BK_FD, BK_BASE };

/* threads=: 1 (default) runs on the calling thread with the model's workspace. */
static int get_threads(PyObject *obj, int *threads)
{
    *threads = 1;
    if (!obj)
        return 0;
    if (get_int(obj, "threads", threads))
        return -1;
    if (*threads < 1 || *threads > 256) {
        PyErr_Format(PyExc_ValueError, "threads must be in 1..256; got %d", *threads);
        return -1;
    }
    return 0;
}

/* The rows of every state for the batch functions, which take one row per state: a batched
 * input as it is, a shared one repeated N times into *buf (zeros when absent and zero is
 * set, NULL when absent otherwise). -1 with MemoryError. */
static int batch_rows(const vin *v, npy_intp N, npy_intp len, int zero, const double **rows,
                      double **buf)
{
    *buf = NULL;
    *rows = NULL;
    if (v->p && v->batched) {
        *rows = v->p;
        return 0;
    }
    if (!v->p && !zero)
        return 0;
    *buf = PyMem_Malloc((size_t)(N * len > 0 ? N * len : 1) * sizeof **buf);
    if (!*buf) {
        PyErr_NoMemory();
        return -1;
    }
    for (npy_intp k = 0; k < N; k++)
        if (v->p)
            memcpy(*buf + k * len, v->p, (size_t)len * sizeof **buf);
        else
            memset(*buf + k * len, 0, (size_t)len * sizeof **buf);
    *rows = *buf;
    return 0;
}

static int batch_load_rows(const lin *l, npy_intp N, const mbd_load **rows, mbd_load **buf)
{
    *buf = NULL;
    *rows = l->p;
    if (!l->p || l->batched)
        return 0;
    *buf = PyMem_Malloc((size_t)(N * l->count) * sizeof **buf);
    if (!*buf) {
        PyErr_NoMemory();
        return -1;
    }
    for (npy_intp k = 0; k < N; k++)
        memcpy(*buf + k * l->count, l->p, (size_t)l->count * sizeof **buf);
    *rows = *buf;
    return 0;
}

/* The model's workspaces for a batch of `threads` (made on first use, kept). */
static mbd_data **model_pool(ModelObject *self, mbd_data *d, int threads)
{
    if (self->npool < threads) {
        mbd_data **p = PyMem_Realloc(self->pool, (size_t)threads * sizeof *p);
        if (!p) {
            PyErr_NoMemory();
            return NULL;
        }
        self->pool = p;
        if (self->npool == 0)
            self->pool[self->npool++] = d;
        while (self->npool < threads) {
            if (!(self->pool[self->npool] = mbd_data_create(self->m))) {
                raise_status(MBD_ERR_NOMEM, "creating the workspaces of a batch");
                return NULL;
            }
            self->npool++;
        }
    }
    return self->pool;
}

/* The model's thread pool with at least `threads` threads, made (again) when it is smaller
 * or was made before a fork; NULL with an exception set when it cannot start. */
static mbd_pool *model_workers(ModelObject *self, int threads)
{
    if (self->workers &&
        (self->workers_pid != (long)getpid() || mbd_pool_threads(self->workers) < threads)) {
        mbd_pool_free(self->workers);   /* a child's copy: the memory only */
        self->workers = NULL;
    }
    if (!self->workers) {
        self->workers = mbd_pool_create(threads);
        self->workers_pid = (long)getpid();
        if (!self->workers)
            raise_status(MBD_ERR_NOMEM, "starting the threads of a batch");
    }
    return self->workers;
}

/* One mbd_*_batch call over the states of s (s->batched), results into out (and wrench for
 * BK_BASE, about point, which is shared); the first failing state's error is raised (the
 * library's message starts "state K: "). 0 on success. */
static int batch_call(ModelObject *self, mbd_data *d, int threads, enum batch_kind kind,
                      state_args *s, double *out, double *wrench, const double *point)
{
    if (s->N > 2147483647) {
        PyErr_SetString(PyExc_ValueError, "a batch has at most 2^31 - 1 states");
        return -1;
    }
    const int n = (int)s->N;
    const double *q, *qd = NULL, *x = NULL;
    const mbd_load *loads = NULL;
    double *bq = NULL, *bqd = NULL, *bx = NULL;
    mbd_load *bl = NULL;
    int rc = -1;
    if (batch_rows(&s->q, s->N, self->nq, 0, &q, &bq) ||
        batch_rows(&s->qd, s->N, self->nv, 0, &qd, &bqd) ||
        batch_rows(&s->x, s->N, self->nv, kind == BK_FD, &x, &bx) ||
        batch_load_rows(&s->loads, s->N, &loads, &bl))
        goto done;
    /* the pool changes only under the workspace lock, with the GIL, before it is let go */
    held hold;
    if (model_hold(self, 0, &hold) < 0)
        goto done;
    mbd_data **pool = model_pool(self, d, threads);
    mbd_pool *workers = pool && threads > 1 ? model_workers(self, threads) : NULL;
    if (!pool || (threads > 1 && !workers)) {
        model_release(&hold);
        goto done;
    }
    if (n >= GIL_RELEASE_MIN_STATES)
        hold.saved = PyEval_SaveThread();
    mbd_batch b = {threads, pool, -1, workers};
    const int nl = s->loads.count;
    mbd_wrench_frame frame = {MBD_WORLD, point, MBD_WORLD};
    int st;
    switch (kind) {
    case BK_ID:
        st = mbd_inverse_dynamics_batch(self->m, &b, n, q, qd, x, loads, nl, out);
        break;
    case BK_BIAS:
        st = mbd_bias_forces_batch(self->m, &b, n, q, qd, out);
        break;
    case BK_MASS:
        st = mbd_mass_matrix_batch(self->m, &b, n, q, out);
        break;
    case BK_FD:
        st = mbd_forward_dynamics_batch(self->m, &b, n, q, qd, x, loads, nl, out);
        break;
    default:
        st = mbd_base_wrench_batch(self->m, &b, n, q, qd, x, loads, nl, &frame, NULL, wrench);
        break;
    }
    model_release(&hold);
    if (st < 0)
        raise_status(st, NULL);
    else
        rc = st > 0 ? warn_status(NULL) : 0;
done:
    PyMem_Free(bq);
    PyMem_Free(bqd);
    PyMem_Free(bx);
    PyMem_Free(bl);
    return rc;
}

static PyObject *Model_inverse_dynamics(ModelObject *self, PyObject *const *args,
                                        Py_ssize_t nargs, PyObject *kwnames)
{
    static const char *const names[] = {"q", "qd", "qdd", "loads", "out", "threads"};
    PyObject *a[6];
    int threads;
    if (parse_args_pos("inverse_dynamics", args, nargs, kwnames, names, 6, 5, 1, a) ||
        get_threads(a[5], &threads))
        return NULL;
    mbd_data *d = model_data(self);
    state_args s;
    if (!d || state_get(self, a[0], a[1], a[2], "qdd", a[3], 1, &s))
        return NULL;
    const npy_intp nv = self->nv;
    PyArrayObject *out = out_get(a[4], s.batched, s.N, 1, &nv, "out");
    if (!out || (a[4] && state_overlap(out, &s))) {
        Py_XDECREF(out);
        state_release(&s);
        return NULL;
    }
    double *tau = (double *)PyArray_DATA(out);
    if (s.batched) {
        int rc = batch_call(self, d, threads, BK_ID, &s, tau, NULL, NULL);
        state_release(&s);
        if (rc) {
            Py_DECREF(out);
            return NULL;
        }
        return (PyObject *)out;
    }
    outcome oc;
    outcome_init(&oc);
    held hold;
    const npy_intp n_run = outcome_hold(&oc, self, s.batched, s.N, &hold);
    for (npy_intp k = 0; k < n_run; k++) {
        int st = mbd_inverse_dynamics(self->m, d, vin_row(&s.q, k), vin_row(&s.qd, k),
                                      vin_row(&s.x, k), lin_row(&s.loads, k), s.loads.count,
                                      tau + k * nv);
        if (outcome_add(&oc, st, k))
            break;
    }
    outcome_release(&hold);
    state_release(&s);
    if (outcome_finish(&oc, s.batched)) {
        Py_DECREF(out);
        return NULL;
    }
    return (PyObject *)out;
}

static PyObject *Model_bias_forces(ModelObject *self, PyObject *const *args, Py_ssize_t nargs,
                                   PyObject *kwnames)
{
    static const char *const names[] = {"q", "qd", "out", "threads"};
    PyObject *a[4];
    int threads;
    if (parse_args_pos("bias_forces", args, nargs, kwnames, names, 4, 3, 1, a) ||
        get_threads(a[3], &threads))
        return NULL;
    mbd_data *d = model_data(self);
    state_args s;
    if (!d || state_get(self, a[0], a[1], NULL, NULL, NULL, 0, &s))
        return NULL;
    const npy_intp nv = self->nv;
    PyArrayObject *out = out_get(a[2], s.batched, s.N, 1, &nv, "out");
    if (!out || (a[2] && state_overlap(out, &s))) {
        Py_XDECREF(out);
        state_release(&s);
        return NULL;
    }
    double *h = (double *)PyArray_DATA(out);
    if (s.batched) {
        int rc = batch_call(self, d, threads, BK_BIAS, &s, h, NULL, NULL);
        state_release(&s);
        if (rc) {
            Py_DECREF(out);
            return NULL;
        }
        return (PyObject *)out;
    }
    outcome oc;
    outcome_init(&oc);
    held hold;
    const npy_intp n_run = outcome_hold(&oc, self, s.batched, s.N, &hold);
    for (npy_intp k = 0; k < n_run; k++) {
        int st = mbd_bias_forces(self->m, d, vin_row(&s.q, k), vin_row(&s.qd, k), h + k * nv);
        if (outcome_add(&oc, st, k))
            break;
    }
    outcome_release(&hold);
    state_release(&s);
    if (outcome_finish(&oc, s.batched)) {
        Py_DECREF(out);
        return NULL;
    }
    return (PyObject *)out;
}

static PyObject *Model_mass_matrix(ModelObject *self, PyObject *const *args, Py_ssize_t nargs,
                                   PyObject *kwnames)
{
    static const char *const names[] = {"q", "out", "threads"};
    PyObject *a[3];
    int threads;
    if (parse_args_pos("mass_matrix", args, nargs, kwnames, names, 3, 2, 1, a) ||
        get_threads(a[2], &threads))
        return NULL;
    mbd_data *d = model_data(self);
    state_args s;
    if (!d || state_get(self, a[0], NULL, NULL, NULL, NULL, 0, &s))
        return NULL;
    const npy_intp inner[2] = {self->nv, self->nv};
    PyArrayObject *out = out_get(a[1], s.batched, s.N, 2, inner, "out");
    if (!out || (a[1] && state_overlap(out, &s))) {
        Py_XDECREF(out);
        state_release(&s);
        return NULL;
    }
    double *M = (double *)PyArray_DATA(out);
    if (s.batched) {
        int rc = batch_call(self, d, threads, BK_MASS, &s, M, NULL, NULL);
        state_release(&s);
        if (rc) {
            Py_DECREF(out);
            return NULL;
        }
        return (PyObject *)out;
    }
    const npy_intp size = inner[0] * inner[1];
    outcome oc;
    outcome_init(&oc);
    held hold;
    const npy_intp n_run = outcome_hold(&oc, self, s.batched, s.N, &hold);
    for (npy_intp k = 0; k < n_run; k++) {
        int st = mbd_mass_matrix(self->m, d, vin_row(&s.q, k), M + k * size);
        if (outcome_add(&oc, st, k))
            break;
    }
    outcome_release(&hold);
    state_release(&s);
    if (outcome_finish(&oc, s.batched)) {
        Py_DECREF(out);
        return NULL;
    }
    return (PyObject *)out;
}

static PyObject *Model_forward_dynamics(ModelObject *self, PyObject *const *args,
                                        Py_ssize_t nargs, PyObject *kwnames)
{
    static const char *const names[] = {"q", "qd", "tau", "loads", "method", "out", "threads"};
    PyObject *a[7];
    int threads;
    if (parse_args_pos("forward_dynamics", args, nargs, kwnames, names, 7, 6, 1, a) ||
        get_threads(a[6], &threads))
        return NULL;
    int crba = 0;
    if (a[4]) {
        if (PyUnicode_Check(a[4]) && PyUnicode_CompareWithASCIIString(a[4], "crba") == 0)
            crba = 1;
        else if (!(PyUnicode_Check(a[4]) && PyUnicode_CompareWithASCIIString(a[4], "aba") == 0)) {
            PyErr_SetString(PyExc_ValueError, "method must be 'aba' or 'crba'");
            return NULL;
        }
    }
    mbd_data *d = model_data(self);
    state_args s;
    if (!d || state_get(self, a[0], a[1], a[2], "tau", a[3], 1, &s))
        return NULL;
    const npy_intp nv = self->nv;
    PyArrayObject *out = out_get(a[5], s.batched, s.N, 1, &nv, "out");
    if (!out || (a[5] && state_overlap(out, &s))) {
        Py_XDECREF(out);
        state_release(&s);
        return NULL;
    }
    double *qdd = (double *)PyArray_DATA(out);
    if (s.batched && !crba) {
        int rc = batch_call(self, d, threads, BK_FD, &s, qdd, NULL, NULL);
        state_release(&s);
        if (rc) {
            Py_DECREF(out);
            return NULL;
        }
        return (PyObject *)out;
    }
    /* tau NULL is zero; the library takes it as required */
    double *zero = NULL;
    if (!s.x.p && nv > 0) {
        zero = PyMem_Calloc((size_t)nv, sizeof *zero);
        if (!zero) {
            Py_DECREF(out);
            state_release(&s);
            return PyErr_NoMemory();
        }
    }
    static const double none[1] = {0.0};
    outcome oc;
    outcome_init(&oc);
    held hold;
    const npy_intp n_run = outcome_hold(&oc, self, s.batched, s.N, &hold);
    for (npy_intp k = 0; k < n_run; k++) {
        const double *tau = s.x.p ? vin_row(&s.x, k) : zero ? zero : none;
        int st = crba ? mbd_forward_dynamics_crba(self->m, d, vin_row(&s.q, k),
                                                  vin_row(&s.qd, k), tau, lin_row(&s.loads, k),
                                                  s.loads.count, qdd + k * nv)
                      : mbd_forward_dynamics(self->m, d, vin_row(&s.q, k), vin_row(&s.qd, k),
                                             tau, lin_row(&s.loads, k), s.loads.count,
                                             qdd + k * nv);
        if (outcome_add(&oc, st, k))
            break;
    }
    outcome_release(&hold);
    PyMem_Free(zero);
    state_release(&s);
    if (outcome_finish(&oc, s.batched)) {
        Py_DECREF(out);
        return NULL;
    }
    return (PyObject *)out;
}

/* joint_wrench(body, q, qd, qdd, loads, axes, point, out) and
 * base_wrench(q, qd, qdd, loads, point, out): inverse dynamics, then the wrench. */
static PyObject *wrench_common(ModelObject *self, PyObject *const *args, Py_ssize_t nargs,
                               PyObject *kwnames, int joint)
{
    static const char *const n_joint[] = {"body", "q", "qd", "qdd", "loads", "axes", "point",
                                          "out"};
    static const char *const n_base[] = {"q", "qd", "qdd", "loads", "point", "out", "threads"};
    PyObject *a[8] = {NULL};
    PyObject **b = joint ? a + 1 : a;   /* b[0..3]: q qd qdd loads */
    if (joint) {
        if (parse_args("joint_wrench", args, nargs, kwnames, n_joint, 8, 2, a))
            return NULL;
    } else if (parse_args_pos("base_wrench", args, nargs, kwnames, n_base, 7, 6, 1, a)) {
        return NULL;
    }
    int threads;
    if (get_threads(joint ? NULL : a[6], &threads))
        return NULL;
    PyObject *axes_obj = joint ? a[5] : NULL;
    PyObject *point_obj = joint ? a[6] : a[4];
    PyObject *out_obj = joint ? a[7] : a[5];
    int body = 0;
    mbd_axes axes = MBD_AXES_WORLD;
    if ((joint && get_body(self, a[0], "body", &body)) || get_axes(axes_obj, &axes))
        return NULL;
    mbd_data *d = model_data(self);
    state_args s;
    if (!d || state_get(self, b[0], b[1], b[2], "qdd", b[3], 1, &s))
        return NULL;
    vin point;
    if (vin_get(point_obj, 3, "point", "3", 0, &point)) {
        state_release(&s);
        return NULL;
    }
    if (point.batched) {
        if (s.batched && point.n != s.N) {
            PyErr_Format(PyExc_ValueError, "q has %ld states but point has %ld", (long)s.N,
                         (long)point.n);
            goto fail;
        }
        s.N = point.n;
        s.batched = 1;
    }
    const npy_intp six = 6;
    PyArrayObject *out = out_get(out_obj, s.batched, s.N, 1, &six, "out");
    if (!out)
        goto fail;
    if (out_obj) {
        vin *pv[1] = {&point};
        if (state_overlap(out, &s) || out_check_overlap(out, pv, 1, NULL)) {
            Py_DECREF(out);
            goto fail;
        }
    }
    double *w = (double *)PyArray_DATA(out);
    if (!joint && s.batched && !point.batched) {
        int rc = batch_call(self, d, threads, BK_BASE, &s, NULL, w, point.p);
        state_release(&s);
        vin_release(&point);
        if (rc) {
            Py_DECREF(out);
            return NULL;
        }
        return (PyObject *)out;
    }
    /* tau is not returned, but the library writes it: a scratch row */
    double *tau = PyMem_Malloc((size_t)(self->nv > 0 ? self->nv : 1) * sizeof *tau);
    if (!tau) {
        Py_DECREF(out);
        PyErr_NoMemory();
        goto fail;
    }
    outcome oc;
    outcome_init(&oc);
    held hold;
    const npy_intp n_run = outcome_hold(&oc, self, s.batched, s.N, &hold);
    for (npy_intp k = 0; k < n_run; k++) {
        int st = mbd_inverse_dynamics(self->m, d, vin_row(&s.q, k), vin_row(&s.qd, k),
                                      vin_row(&s.x, k), lin_row(&s.loads, k), s.loads.count,
                                      tau);
        if (outcome_add(&oc, st, k))
            break;
        st = joint ? mbd_joint_wrench(self->m, d, body, axes, vin_row(&point, k), w + 6 * k)
                   : mbd_base_wrench(self->m, d, vin_row(&point, k), w + 6 * k);
        if (outcome_add(&oc, st, k))
            break;
    }
    outcome_release(&hold);
    PyMem_Free(tau);
    state_release(&s);
    vin_release(&point);
    if (outcome_finish(&oc, s.batched)) {
        Py_DECREF(out);
        return NULL;
    }
    return (PyObject *)out;
fail:
    state_release(&s);
    vin_release(&point);
    return NULL;
}

static PyObject *Model_joint_wrench(ModelObject *self, PyObject *const *args, Py_ssize_t nargs,
                                    PyObject *kwnames)
{
    return wrench_common(self, args, nargs, kwnames, 1);
}
static PyObject *Model_base_wrench(ModelObject *self, PyObject *const *args, Py_ssize_t nargs,
                                   PyObject *kwnames)
{
    return wrench_common(self, args, nargs, kwnames, 0);
}

/* Kinematic queries: mbd_kinematics per state, then one query of one body. */
enum kin_query {
    KIN_POSE, KIN_VELOCITY, KIN_ACCELERATION, KIN_POINT_POSITION, KIN_POINT_VELOCITY,
    KIN_POINT_ACCELERATION
};

static PyObject *kin_common(ModelObject *self, PyObject *const *args, Py_ssize_t nargs,
                            PyObject *kwnames, enum kin_query kind)
{
    /* every query: (body, [point,] q, qd, qdd, axes, out); pose has no point, no axes */
    static const char *const n_pose[] = {"body", "q", "out"};
    static const char *const n_vel[] = {"body", "q", "qd", "axes", "out"};
    static const char *const n_acc[] = {"body", "q", "qd", "qdd", "axes", "out"};
    static const char *const n_ppos[] = {"body", "point", "q", "out"};
    static const char *const n_pvel[] = {"body", "point", "q", "qd", "axes", "out"};
    static const char *const n_pacc[] = {"body", "point", "q", "qd", "qdd", "axes", "out"};
    static const char *const fnames[] = {"body_pose", "body_velocity", "body_acceleration",
                                         "point_position", "point_velocity",
                                         "point_acceleration"};
    PyObject *a[7];
    PyObject *body_obj, *point_obj = NULL, *q = NULL, *qd = NULL, *qdd = NULL, *axes_obj = NULL,
                                   *out_obj = NULL;
    int rc;
    switch (kind) {
    case KIN_POSE:
        rc = parse_args(fnames[kind], args, nargs, kwnames, n_pose, 3, 2, a);
        q = a[1], out_obj = a[2];
        break;
    case KIN_VELOCITY:
        rc = parse_args(fnames[kind], args, nargs, kwnames, n_vel, 5, 2, a);
        q = a[1], qd = a[2], axes_obj = a[3], out_obj = a[4];
        break;
    case KIN_ACCELERATION:
        rc = parse_args(fnames[kind], args, nargs, kwnames, n_acc, 6, 2, a);
        q = a[1], qd = a[2], qdd = a[3], axes_obj = a[4], out_obj = a[5];
        break;
    case KIN_POINT_POSITION:
        rc = parse_args(fnames[kind], args, nargs, kwnames, n_ppos, 4, 3, a);
        point_obj = a[1], q = a[2], out_obj = a[3];
        break;
    case KIN_POINT_VELOCITY:
        rc = parse_args(fnames[kind], args, nargs, kwnames, n_pvel, 6, 3, a);
        point_obj = a[1], q = a[2], qd = a[3], axes_obj = a[4], out_obj = a[5];
        break;
    default:
        rc = parse_args(fnames[kind], args, nargs, kwnames, n_pacc, 7, 3, a);
        point_obj = a[1], q = a[2], qd = a[3], qdd = a[4], axes_obj = a[5], out_obj = a[6];
        break;
    }
    if (rc)
        return NULL;
    body_obj = a[0];
    int body;
    mbd_axes axes;
    if (get_body(self, body_obj, "body", &body) || get_axes(axes_obj, &axes))
        return NULL;
    mbd_data *d = model_data(self);
    state_args s;
    if (!d || state_get(self, q, qd, qdd, "qdd", NULL, 0, &s))
        return NULL;
    vin point;
    if (vin_get(point_obj, 3, "point", "3", kind >= KIN_POINT_POSITION, &point)) {
        state_release(&s);
        return NULL;
    }
    PyArrayObject *o1 = NULL, *o2 = NULL;
    PyObject *result = NULL;
    if (point.batched) {
        if (s.batched && point.n != s.N) {
            PyErr_Format(PyExc_ValueError, "q has %ld states but point has %ld", (long)s.N,
                         (long)point.n);
            goto done;
        }
        s.N = point.n;
        s.batched = 1;
    }
    vin *pv[1] = {&point};
    if (kind == KIN_POSE) {
        /* out=(R, p) */
        PyObject *oR = NULL, *op = NULL;
        if (out_obj) {
            if (!PyTuple_Check(out_obj) || PyTuple_GET_SIZE(out_obj) != 2) {
                PyErr_SetString(PyExc_TypeError, "out must be a tuple (R, p) of arrays");
                goto done;
            }
            oR = PyTuple_GET_ITEM(out_obj, 0);
            op = PyTuple_GET_ITEM(out_obj, 1);
        }
        const npy_intp i33[2] = {3, 3}, i3 = 3;
        if (!(o1 = out_get(oR, s.batched, s.N, 2, i33, "out[0]")) ||
            !(o2 = out_get(op, s.batched, s.N, 1, &i3, "out[1]")))
            goto done;
        if (out_obj && (state_overlap(o1, &s) || state_overlap(o2, &s) ||
                        ranges_overlap(o1, PyArray_DATA(o2), (size_t)PyArray_NBYTES(o2)))) {
            if (!PyErr_Occurred())
                PyErr_SetString(PyExc_ValueError, "out[0] and out[1] must not share memory");
            goto done;
        }
    } else {
        const npy_intp n = kind == KIN_VELOCITY || kind == KIN_ACCELERATION ? 6 : 3;
        if (!(o1 = out_get(out_obj, s.batched, s.N, 1, &n, "out")))
            goto done;
        if (out_obj && (state_overlap(o1, &s) || out_check_overlap(o1, pv, 1, NULL)))
            goto done;
    }
    double *r1 = (double *)PyArray_DATA(o1);
    double *r2 = o2 ? (double *)PyArray_DATA(o2) : NULL;
    outcome oc;
    outcome_init(&oc);
    held hold;
    const npy_intp n_run = outcome_hold(&oc, self, s.batched, s.N, &hold);
    for (npy_intp k = 0; k < n_run; k++) {
        int st = mbd_kinematics(self->m, d, vin_row(&s.q, k), vin_row(&s.qd, k),
                                vin_row(&s.x, k));
        if (outcome_add(&oc, st, k))
            break;
        const double *pt = vin_row(&point, k);
        switch (kind) {
        case KIN_POSE:
            st = mbd_body_pose(self->m, d, body, r1 + 9 * k, r2 + 3 * k);
            break;
        case KIN_VELOCITY:
            st = mbd_body_velocity(self->m, d, body, axes, r1 + 6 * k);
            break;
        case KIN_ACCELERATION:
            st = mbd_body_acceleration(self->m, d, body, axes, r1 + 6 * k);
            break;
        case KIN_POINT_POSITION:
            st = mbd_point_position(self->m, d, body, pt, r1 + 3 * k);
            break;
        case KIN_POINT_VELOCITY:
            st = mbd_point_velocity(self->m, d, body, pt, axes, r1 + 3 * k);
            break;
        default:
            st = mbd_point_acceleration(self->m, d, body, pt, axes, r1 + 3 * k);
            break;
        }
        if (outcome_add(&oc, st, k))
            break;
    }
    outcome_release(&hold);
    if (outcome_finish(&oc, s.batched))
        goto done;
    if (kind == KIN_POSE)
        result = PyTuple_Pack(2, (PyObject *)o1, (PyObject *)o2);
    else {
        result = (PyObject *)o1;
        o1 = NULL;
    }
done:
    Py_XDECREF(o1);
    Py_XDECREF(o2);
    state_release(&s);
    vin_release(&point);
    return result;
}

#define KIN_METHOD(fn, kind)                                                                  \
    static PyObject *Model_##fn(ModelObject *self, PyObject *const *args, Py_ssize_t nargs,    \
                                PyObject *kwnames)                                            \
    {                                                                                         \
        return kin_common(self, args, nargs, kwnames, kind);                                  \
    }
KIN_METHOD(body_pose, KIN_POSE)
KIN_METHOD(body_velocity, KIN_VELOCITY)
KIN_METHOD(body_acceleration, KIN_ACCELERATION)
KIN_METHOD(point_position, KIN_POINT_POSITION)
KIN_METHOD(point_velocity, KIN_POINT_VELOCITY)
KIN_METHOD(point_acceleration, KIN_POINT_ACCELERATION)

/* energy (q, qd) -> [kinetic, potential]; center_of_mass (q) -> com; momentum (q, qd, point) */
enum sys_query { SYS_ENERGY, SYS_COM, SYS_MOMENTUM };

static PyObject *sys_common(ModelObject *self, PyObject *const *args, Py_ssize_t nargs,
                            PyObject *kwnames, enum sys_query kind)
{
    static const char *const n_en[] = {"q", "qd", "out"};
    static const char *const n_com[] = {"q", "out"};
    static const char *const n_mom[] = {"q", "qd", "point", "out"};
    PyObject *a[4] = {NULL, NULL, NULL, NULL};
    PyObject *q, *qd = NULL, *point_obj = NULL, *out_obj;
    int rc;
    if (kind == SYS_ENERGY) {
        rc = parse_args("energy", args, nargs, kwnames, n_en, 3, 1, a);
        q = a[0], qd = a[1], out_obj = a[2];
    } else if (kind == SYS_COM) {
        rc = parse_args("center_of_mass", args, nargs, kwnames, n_com, 2, 1, a);
        q = a[0], out_obj = a[1];
    } else {
        rc = parse_args("momentum", args, nargs, kwnames, n_mom, 4, 1, a);
        q = a[0], qd = a[1], point_obj = a[2], out_obj = a[3];
    }
    if (rc)
        return NULL;
    mbd_data *d = model_data(self);
    state_args s;
    if (!d || state_get(self, q, qd, NULL, NULL, NULL, 0, &s))
        return NULL;
    vin point;
    if (vin_get(point_obj, 3, "point", "3", 0, &point)) {
        state_release(&s);
        return NULL;
    }
    PyArrayObject *out = NULL;
    if (point.batched) {
        if (s.batched && point.n != s.N) {
            PyErr_Format(PyExc_ValueError, "q has %ld states but point has %ld", (long)s.N,
                         (long)point.n);
            goto fail;
        }
        s.N = point.n;
        s.batched = 1;
    }
    const npy_intp n = kind == SYS_ENERGY ? 2 : kind == SYS_COM ? 3 : 6;
    vin *pv[1] = {&point};
    if (!(out = out_get(out_obj, s.batched, s.N, 1, &n, "out")) ||
        (out_obj && (state_overlap(out, &s) || out_check_overlap(out, pv, 1, NULL))))
        goto fail;
    double *r = (double *)PyArray_DATA(out);
    outcome oc;
    outcome_init(&oc);
    held hold;
    const npy_intp n_run = outcome_hold(&oc, self, s.batched, s.N, &hold);
    for (npy_intp k = 0; k < n_run; k++) {
        int st;
        if (kind == SYS_ENERGY)
            st = mbd_energy(self->m, d, vin_row(&s.q, k), vin_row(&s.qd, k), r + 2 * k,
                            r + 2 * k + 1);
        else if (kind == SYS_COM)
            st = mbd_center_of_mass(self->m, d, vin_row(&s.q, k), r + 3 * k, NULL);
        else
            st = mbd_momentum(self->m, d, vin_row(&s.q, k), vin_row(&s.qd, k),
                              vin_row(&point, k), r + 6 * k);
        if (outcome_add(&oc, st, k))
            break;
    }
    outcome_release(&hold);
    state_release(&s);
    vin_release(&point);
    if (outcome_finish(&oc, s.batched)) {
        Py_DECREF(out);
        return NULL;
    }
    return (PyObject *)out;
fail:
    Py_XDECREF(out);
    state_release(&s);
    vin_release(&point);
    return NULL;
}

static PyObject *Model_energy(ModelObject *self, PyObject *const *args, Py_ssize_t nargs,
                              PyObject *kwnames)
{
    return sys_common(self, args, nargs, kwnames, SYS_ENERGY);
}
static PyObject *Model_center_of_mass(ModelObject *self, PyObject *const *args,
                                      Py_ssize_t nargs, PyObject *kwnames)
{
    return sys_common(self, args, nargs, kwnames, SYS_COM);
}
static PyObject *Model_momentum(ModelObject *self, PyObject *const *args, Py_ssize_t nargs,
                                PyObject *kwnames)
{
    return sys_common(self, args, nargs, kwnames, SYS_MOMENTUM);
}

/* _bench_inverse_dynamics(q, qd, qdd, reps) -> ns per bare C call (the benchmark's yardstick:
 * the same library, the same workspace, no Python in the loop). q, qd, qdd (N, n) arrays are
 * walked state by state, reps times, each state's tau written to its own row. */
static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return 1e9 * (double)ts.tv_sec + (double)ts.tv_nsec;
}

static PyObject *Model_bench_id(ModelObject *self, PyObject *args)
{
    PyObject *q, *qd, *qdd;
    long reps;
    if (!PyArg_ParseTuple(args, "OOOl", &q, &qd, &qdd, &reps))
        return NULL;
    mbd_data *d = model_data(self);
    state_args s;
    if (!d || state_get(self, q, qd, qdd, "qdd", NULL, 0, &s))
        return NULL;
    /* one result row per state, as a C batch writes them */
    const size_t nv = (size_t)self->nv;
    double *tau = PyMem_Malloc(((size_t)s.N * nv + 1) * sizeof *tau);
    if (!tau) {
        state_release(&s);
        return PyErr_NoMemory();
    }
    int bad = 0;
    held h;
    if (model_hold(self, 1, &h) < 0) {
        PyMem_Free(tau);
        state_release(&s);
        return NULL;
    }
    const double t0 = now_ns();
    for (long r = 0; r < reps; r++)
        for (npy_intp k = 0; k < s.N; k++)
            bad |= mbd_inverse_dynamics(self->m, d, vin_row(&s.q, k), vin_row(&s.qd, k),
                                        vin_row(&s.x, k), NULL, 0, tau + (size_t)k * nv) < 0;
    const double t1 = now_ns();
    model_release(&h);
    PyMem_Free(tau);
    state_release(&s);
    if (bad)
        return raise_status(MBD_ERR_ARGUMENT, "benchmark states");
    return PyFloat_FromDouble((t1 - t0) / ((double)reps * (double)s.N));
}

#define FAST (METH_FASTCALL | METH_KEYWORDS)
#include "_core_derivatives.h"
#include "_core_toolkit.h"

static PyMethodDef Model_methods[] = {
    {"_set_gravity", (PyCFunction)Model_set_gravity, METH_O, NULL},
    {"_set_strict", (PyCFunction)Model_set_strict, METH_O, NULL},
    {"_add_body", (PyCFunction)(void (*)(void))Model_add_body, METH_FASTCALL, NULL},
    {"_load_urdf", (PyCFunction)Model_load_urdf, METH_VARARGS, NULL},
    {"_body_def", (PyCFunction)Model_body_def, METH_O, NULL},
    {"_bench_inverse_dynamics", (PyCFunction)Model_bench_id, METH_VARARGS, NULL},
    {"finalize", (PyCFunction)Model_finalize, METH_NOARGS,
     "finalize()\n\nValidates and freezes the model (mbd_model_finalize); afterwards it is "
     "read-only\nand the algorithms can run. Warnings become mbd.MbdWarning."},
    {"find_body", (PyCFunction)Model_find_body, METH_O,
     "find_body(name) -> int\n\nThe id of the body called name, or -1."},
    {"neutral_configuration", (PyCFunction)Model_neutral_configuration, METH_NOARGS,
     "neutral_configuration() -> q\n\nThe zero configuration (nq,): all coordinates 0, "
     "free-joint quaternions (1, 0, 0, 0)."},
    {"integrate_configuration", (PyCFunction)(void (*)(void))Model_integrate_configuration, FAST,
     "integrate_configuration(q, v, dt, out=None) -> q_new\n\nq (+) v dt: coordinates moved "
     "along the velocity v for time dt (quaternions stay\nunit). q (nq,) or (N, nq), v (nv,) "
     "or (N, nv)."},
    {"configuration_difference", (PyCFunction)(void (*)(void))Model_configuration_difference,
     FAST,
     "configuration_difference(q0, q1, dt, out=None) -> v\n\n(q1 (-) q0) / dt, the inverse of "
     "integrate_configuration (dt != 0)."},
    {"inverse_dynamics", (PyCFunction)(void (*)(void))Model_inverse_dynamics, FAST,
     "inverse_dynamics(q, qd=None, qdd=None, loads=None, out=None, *, threads=1) -> tau\n\n"
     "Recursive Newton-Euler: tau = M(q) qdd + h(q, qd) - sum J^T loads.\n"
     "q (nq,) or (N, nq); qd, qdd (nv,) or (N, nv), None for zero; loads a sequence of\n"
     "mbd.Load or a load_dtype array (nloads,) or (N, nloads). Returns (nv,) or (N, nv).\n"
     "The tau of a floating or spherical joint's angular DOFs are E^T n (conjugate to the\n"
     "Tait-Bryan rates), not torques. A batch runs through mbd_inverse_dynamics_batch on\n"
     "threads threads (results identical to single calls for any threads)."},
    {"bias_forces", (PyCFunction)(void (*)(void))Model_bias_forces, FAST,
     "bias_forces(q, qd=None, out=None, *, threads=1) -> h\n\nCoriolis, centrifugal and "
     "gravity forces h(q, qd), (nv,) or (N, nv); a batch\nthrough mbd_bias_forces_batch on "
     "threads threads."},
    {"mass_matrix", (PyCFunction)(void (*)(void))Model_mass_matrix, FAST,
     "mass_matrix(q, out=None, *, threads=1) -> M\n\nThe joint-space mass matrix M(q) by the "
     "composite-rigid-body algorithm,\n(nv, nv) or (N, nv, nv), both triangles filled; a "
     "batch through\nmbd_mass_matrix_batch on threads threads."},
    {"forward_dynamics", (PyCFunction)(void (*)(void))Model_forward_dynamics, FAST,
     "forward_dynamics(q, qd=None, tau=None, loads=None, method='aba', out=None,\n"
     "                 *, threads=1) -> qdd\n\n"
     "qdd = M^-1 (tau + sum J^T loads - h) by the articulated-body algorithm ('aba')\n"
     "or by CRBA and the tree-sparse L^T D L factorisation ('crba'). An 'aba' batch runs\n"
     "through mbd_forward_dynamics_batch on threads threads ('crba' loops on one thread)."},
    {"joint_wrench", (PyCFunction)(void (*)(void))Model_joint_wrench, FAST,
     "joint_wrench(body, q, qd=None, qdd=None, loads=None, axes='world', point=None,\n"
     "             out=None) -> wrench\n\n"
     "Inverse dynamics, then the wrench [torque; force] that body's joint transmits (what\n"
     "the parent applies to the body and its subtree), in axes 'world' or 'body', about\n"
     "point given in the same axes ((3,) or one per state (N, 3); None: the library's\n"
     "default, mbd_joint_wrench with a NULL point). body: id or name. (6,) or (N, 6)."},
    {"base_wrench", (PyCFunction)(void (*)(void))Model_base_wrench, FAST,
     "base_wrench(q, qd=None, qdd=None, loads=None, point=None, out=None, *, threads=1)\n"
     "            -> wrench\n\n"
     "Inverse dynamics, then the wrench the world applies to the whole mechanism, world\n"
     "axes, about point (world coordinates; None: the world origin). (6,) or (N, 6). A\n"
     "batch with one point runs through mbd_base_wrench_batch on threads threads."},
    {"body_pose", (PyCFunction)(void (*)(void))Model_body_pose, FAST,
     "body_pose(body, q, out=None) -> (R, p)\n\nThe body frame's rotation R (body axes in "
     "world coordinates) and origin p:\n(3, 3) and (3,), or (N, 3, 3) and (N, 3); "
     "out=(R, p) to write into."},
    {"body_velocity", (PyCFunction)(void (*)(void))Model_body_velocity, FAST,
     "body_velocity(body, q, qd=None, axes='world', out=None) -> v\n\n[omega; velocity of "
     "the body origin] in world or body axes, (6,) or (N, 6)."},
    {"body_acceleration", (PyCFunction)(void (*)(void))Model_body_acceleration, FAST,
     "body_acceleration(body, q, qd=None, qdd=None, axes='world', out=None) -> a\n\n"
     "[angular acceleration; acceleration of the body origin], (6,) or (N, 6)."},
    {"point_position", (PyCFunction)(void (*)(void))Model_point_position, FAST,
     "point_position(body, point, q, out=None) -> p\n\nWorld position of a body-fixed point "
     "given in body coordinates, (3,) or (N, 3)."},
    {"point_velocity", (PyCFunction)(void (*)(void))Model_point_velocity, FAST,
     "point_velocity(body, point, q, qd=None, axes='world', out=None) -> v\n\nVelocity of a "
     "body-fixed point (body coordinates) in world or body axes."},
    {"point_acceleration", (PyCFunction)(void (*)(void))Model_point_acceleration, FAST,
     "point_acceleration(body, point, q, qd=None, qdd=None, axes='world', out=None) -> a\n\n"
     "Acceleration of a body-fixed point (body coordinates) in world or body axes."},
    {"energy", (PyCFunction)(void (*)(void))Model_energy, FAST,
     "energy(q, qd=None, out=None) -> [kinetic, potential]\n\nKinetic energy and potential "
     "energy V = -sum m_i g . c_i, (2,) or (N, 2)."},
    {"center_of_mass", (PyCFunction)(void (*)(void))Model_center_of_mass, FAST,
     "center_of_mass(q, out=None) -> c\n\nThe system's centre of mass in world coordinates, "
     "(3,) or (N, 3)."},
    {"momentum", (PyCFunction)(void (*)(void))Model_momentum, FAST,
     "momentum(q, qd=None, point=None, out=None) -> h\n\nSpatial momentum [angular about "
     "point; linear], world axes; point in world\ncoordinates (None: the world origin). "
     "(6,) or (N, 6)."},
    DERIV_METHODS
    TOOLKIT_METHODS
    {NULL, NULL, 0, NULL}};

static PyGetSetDef Model_getset[] = {
    {"nq", (getter)Model_get_nq, NULL, "number of position coordinates", NULL},
    {"nv", (getter)Model_get_nv, NULL, "number of velocity coordinates (DOF)", NULL},
    {"nbody", (getter)Model_get_nbody, NULL, "number of bodies", NULL},
    {"finalized", (getter)Model_get_finalized, NULL, "whether finalize() has run", NULL},
    {"total_mass", (getter)Model_get_total_mass, NULL, "sum of the body masses [kg]", NULL},
    {"gravity", (getter)Model_get_gravity, NULL, "gravity acceleration, world axes", NULL},
    {"dof_names", (getter)Model_get_dof_names, NULL,
     "DOF names JOINT.coord (tuple of nv; empty before finalize())", NULL},
    {"q_names", (getter)Model_get_q_names, NULL,
     "coordinate names (tuple of nq; empty before finalize())", NULL},
    {"_warning_text", (getter)Model_get_warning_text, NULL, NULL, NULL},
    TOOLKIT_GETSETS
    {NULL, NULL, NULL, NULL, NULL}};

static PyTypeObject ModelType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "mbd._core.Model",
    .tp_basicsize = sizeof(ModelObject),
    .tp_dealloc = (destructor)Model_dealloc,
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_BASETYPE,
    .tp_doc = "A libmbd model and its workspace (the C core of mbd.Model).",
    .tp_methods = Model_methods,
    .tp_getset = Model_getset,
    .tp_new = Model_new,
};

#include "_core_sim.h"
#include "_core_constraints.h"

/* ---- module functions: rotations ------------------------------------------------------------ */

static PyObject *f_rotation_from_tait_bryan(PyObject *mod, PyObject *arg)
{
    (void)mod;
    double tb[3], R[9];
    if (get_fixed(arg, 3, "tait_bryan", tb))
        return NULL;
    mbd_rotation_from_tait_bryan(R, tb);
    return new_matrix(3, 3, R);
}

static PyObject *f_rotation_from_rpy(PyObject *mod, PyObject *arg)
{
    (void)mod;
    double rpy[3], R[9];
    if (get_fixed(arg, 3, "rpy", rpy))
        return NULL;
    mbd_rotation_from_rpy(R, rpy);
    return new_matrix(3, 3, R);
}

static PyObject *f_tait_bryan_from_rotation(PyObject *mod, PyObject *arg)
{
    (void)mod;
    double tb[3], R[9];
    if (get_fixed(arg, 9, "R", R))
        return NULL;
    int st = mbd_tait_bryan_from_rotation(tb, R);
    if (st < 0)
        return raise_status(st, NULL);
    return new_vector(3, tb);
}

static PyObject *f_rotation_from_quaternion(PyObject *mod, PyObject *arg)
{
    (void)mod;
    double qu[4], R[9];
    if (get_fixed(arg, 4, "quaternion", qu))
        return NULL;
    int st = mbd_rotation_from_quaternion(R, qu);
    if (st < 0)
        return raise_status(st, NULL);
    return new_matrix(3, 3, R);
}

static PyObject *f_quaternion_from_rotation(PyObject *mod, PyObject *arg)
{
    (void)mod;
    double qu[4], R[9];
    if (get_fixed(arg, 9, "R", R))
        return NULL;
    int st = mbd_quaternion_from_rotation(qu, R);
    if (st < 0)
        return raise_status(st, NULL);
    return new_vector(4, qu);
}

static PyObject *f_tait_bryan_rate_matrix(PyObject *mod, PyObject *arg)
{
    (void)mod;
    double tb[3], E[9];
    if (get_fixed(arg, 3, "tait_bryan", tb))
        return NULL;
    mbd_tait_bryan_rate_matrix(E, tb);
    return new_matrix(3, 3, E);
}

static PyObject *f_tait_bryan_rates(PyObject *mod, PyObject *args)
{
    (void)mod;
    PyObject *a, *b;
    if (!PyArg_ParseTuple(args, "OO", &a, &b))
        return NULL;
    double tb[3], om[3], r[3];
    if (get_fixed(a, 3, "tait_bryan", tb) || get_fixed(b, 3, "omega", om))
        return NULL;
    int st = mbd_tait_bryan_rates(r, tb, om);
    if (st < 0)
        return raise_status(st, NULL);
    return new_vector(3, r);
}

static PyObject *f_floating_to_free(PyObject *mod, PyObject *args)
{
    (void)mod;
    PyObject *a, *b = Py_None;
    if (!PyArg_ParseTuple(args, "O|O", &a, &b))
        return NULL;
    double q6[6], qd6[6], q7[7], v6[6];
    if (get_fixed(a, 6, "q", q6) || (b != Py_None && get_fixed(b, 6, "qd", qd6)))
        return NULL;
    int st = mbd_floating_to_free(q6, b != Py_None ? qd6 : NULL, q7, b != Py_None ? v6 : NULL);
    if (st < 0)
        return raise_status(st, NULL);
    if (b == Py_None)
        return new_vector(7, q7);
    return Py_BuildValue("(NN)", new_vector(7, q7), new_vector(6, v6));
}

static PyObject *f_free_to_floating(PyObject *mod, PyObject *args)
{
    (void)mod;
    PyObject *a, *b = Py_None;
    if (!PyArg_ParseTuple(args, "O|O", &a, &b))
        return NULL;
    double q7[7], v6[6], q6[6], qd6[6];
    if (get_fixed(a, 7, "q", q7) || (b != Py_None && get_fixed(b, 6, "v", v6)))
        return NULL;
    int st = mbd_free_to_floating(q7, b != Py_None ? v6 : NULL, q6, b != Py_None ? qd6 : NULL);
    if (st < 0)
        return raise_status(st, NULL);
    if (b == Py_None)
        return new_vector(6, q6);
    return Py_BuildValue("(NN)", new_vector(6, q6), new_vector(6, qd6));
}

static PyObject *f_status_name(PyObject *mod, PyObject *arg)
{
    (void)mod;
    int st;
    if (get_int(arg, "status", &st))
        return NULL;
    return PyUnicode_FromString(mbd_status_name(st));
}

static PyObject *f_body_default(PyObject *mod, PyObject *unused)
{
    (void)mod;
    (void)unused;
    mbd_body_def d = mbd_body_default();
    return Py_BuildValue("(zziiNdNNdNNidddddd)", d.name, d.joint_name, d.parent, (int)d.joint,
                         vec3_tuple(d.axis, 3), d.pitch, vec3_tuple(d.pos, 3),
                         vec3_tuple(d.tait_bryan, 3), d.mass, vec3_tuple(d.com, 3),
                         vec3_tuple(d.inertia, 9), d.has_limits, d.lower, d.upper, d.effort,
                         d.velocity, d.damping, d.friction);
}

static PyObject *f_urdf_default_options(PyObject *mod, PyObject *unused)
{
    (void)mod;
    (void)unused;
    mbd_urdf_options o = mbd_urdf_default_options();
    return Py_BuildValue("(NNN)", PyBool_FromLong(o.floating_base),
                         PyBool_FromLong(o.merge_fixed), PyBool_FromLong(o.strict));
}

static PyObject *f_copies(PyObject *mod, PyObject *unused)
{
    (void)mod;
    (void)unused;
    return PyLong_FromLong(copies_made);
}

static PyObject *f_set_error_class(PyObject *mod, PyObject *cls)
{
    (void)mod;
    Py_INCREF(cls);
    Py_XSETREF(Error, cls);
    Py_RETURN_NONE;
}

static PyObject *f_set_load_converter(PyObject *mod, PyObject *fn)
{
    (void)mod;
    Py_INCREF(fn);
    Py_XSETREF(load_converter, fn);
    Py_RETURN_NONE;
}

static PyMethodDef module_methods[] = {
    {"rotation_from_tait_bryan", f_rotation_from_tait_bryan, METH_O,
     "rotation_from_tait_bryan(tb) -> R\n\nR = Rx(theta) Ry(psi) Rz(phi), (3, 3)."},
    {"rotation_from_rpy", f_rotation_from_rpy, METH_O,
     "rotation_from_rpy(rpy) -> R\n\nURDF's fixed-axis roll-pitch-yaw: Rz(yaw) Ry(pitch) "
     "Rx(roll)."},
    {"tait_bryan_from_rotation", f_tait_bryan_from_rotation, METH_O,
     "tait_bryan_from_rotation(R) -> tb\n\nAngles (theta, psi, phi) of a rotation, psi in "
     "[-pi/2, pi/2]."},
    {"rotation_from_quaternion", f_rotation_from_quaternion, METH_O,
     "rotation_from_quaternion(q) -> R\n\nRotation of a quaternion (w, x, y, z), normalised "
     "first."},
    {"quaternion_from_rotation", f_quaternion_from_rotation, METH_O,
     "quaternion_from_rotation(R) -> q\n\nUnit quaternion (w, x, y, z) of a rotation."},
    {"tait_bryan_rate_matrix", f_tait_bryan_rate_matrix, METH_O,
     "tait_bryan_rate_matrix(tb) -> E\n\nomega_parent = E [theta_dot, psi_dot, phi_dot]."},
    {"tait_bryan_rates", f_tait_bryan_rates, METH_VARARGS,
     "tait_bryan_rates(tb, omega) -> rates\n\nThe inverse of E: rates from an angular "
     "velocity in parent axes."},
    {"floating_to_free", f_floating_to_free, METH_VARARGS,
     "floating_to_free(q6, qd6=None) -> q7 or (q7, v6)\n\nA Tait-Bryan floating joint's "
     "state as a free joint's."},
    {"free_to_floating", f_free_to_floating, METH_VARARGS,
     "free_to_floating(q7, v6=None) -> q6 or (q6, qd6)\n\nA free joint's state as a "
     "Tait-Bryan floating joint's."},
    {"status_name", f_status_name, METH_O,
     "status_name(status) -> str\n\nThe constant name of a status code (mbd_status_name)."},
    {"_body_default", f_body_default, METH_NOARGS, NULL},
    {"_urdf_default_options", f_urdf_default_options, METH_NOARGS, NULL},
    {"_copies", f_copies, METH_NOARGS, NULL},
    {"_set_load_converter", f_set_load_converter, METH_O, NULL},
    {"_set_error_class", f_set_error_class, METH_O, NULL},
    DERIV_FUNCTIONS
    TOOLKIT_FUNCTIONS
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module_def = {
    PyModuleDef_HEAD_INIT, "mbd._core", "The C core of the mbd package (libmbd).", -1,
    module_methods, NULL, NULL, NULL, NULL};

/* numpy dtype with mbd_load's layout */
static PyArray_Descr *make_load_descr(void)
{
    PyObject *spec = Py_BuildValue(
        "{s:[ssssss],s:[ssssss],s:[nnnnnn],s:n}", "names", "body", "point_axes", "point",
        "vector_axes", "force", "torque", "formats", "i4", "i4", "(3,)f8", "i4", "(3,)f8",
        "(3,)f8", "offsets", (Py_ssize_t)offsetof(mbd_load, body),
        (Py_ssize_t)offsetof(mbd_load, point_axes), (Py_ssize_t)offsetof(mbd_load, point),
        (Py_ssize_t)offsetof(mbd_load, vector_axes), (Py_ssize_t)offsetof(mbd_load, force),
        (Py_ssize_t)offsetof(mbd_load, torque), "itemsize", (Py_ssize_t)sizeof(mbd_load));
    if (!spec)
        return NULL;
    PyArray_Descr *descr = NULL;
    int ok = PyArray_DescrConverter(spec, &descr);
    Py_DECREF(spec);
    return ok ? descr : NULL;
}

PyMODINIT_FUNC PyInit__core(void);
PyMODINIT_FUNC PyInit__core(void)
{
    import_array();
    _Static_assert(sizeof(mbd_axes) == 4 && sizeof(int) == 4, "mbd_load fields are 4-byte ints");
    PyObject *m = PyModule_Create(&module_def);
    if (!m)
        return NULL;
    Error = PyErr_NewExceptionWithDoc(
        "mbd.Error",
        "A libmbd call failed. Attributes: status (the negative status code), name (its\n"
        "constant name, e.g. 'MBD_ERR_INERTIA') and message (mbd_last_message()).",
        NULL, NULL);
    MbdWarning = PyErr_NewExceptionWithDoc(
        "mbd.MbdWarning", "A libmbd call succeeded with a warning (MBD_WARNING).",
        PyExc_UserWarning, NULL);
    StopSimulation = PyErr_NewExceptionWithDoc(
        "mbd.StopSimulation",
        "Raise it from a simulation's control or log callback to stop the run.", NULL, NULL);
    load_descr = make_load_descr();
    if (!Error || !MbdWarning || !StopSimulation || !load_descr || make_toolkit_descrs() < 0 ||
        PyType_Ready(&ModelType) < 0 || PyType_Ready(&SimType) < 0 ||
        PyType_Ready(&ConsType) < 0)
        goto fail;
    Py_INCREF(Error);
    Py_INCREF(MbdWarning);
    Py_INCREF(StopSimulation);
    Py_INCREF(load_descr);
    Py_INCREF(&ModelType);
    Py_INCREF(&SimType);
    Py_INCREF(&ConsType);
    if (PyModule_AddObject(m, "_Error", Error) < 0 ||
        PyModule_AddObject(m, "MbdWarning", MbdWarning) < 0 ||
        PyModule_AddObject(m, "StopSimulation", StopSimulation) < 0 ||
        PyModule_AddObject(m, "load_dtype", (PyObject *)load_descr) < 0 ||
        PyModule_AddObjectRef(m, "friction_dtype", (PyObject *)friction_descr) < 0 ||
        PyModule_AddObjectRef(m, "actuator_dtype", (PyObject *)actuator_descr) < 0 ||
        PyModule_AddObjectRef(m, "actuator_output_dtype", (PyObject *)actuator_output_descr) < 0 ||
        PyModule_AddObject(m, "Model", (PyObject *)&ModelType) < 0 ||
        PyModule_AddObject(m, "Simulation", (PyObject *)&SimType) < 0 ||
        PyModule_AddObject(m, "Constraints", (PyObject *)&ConsType) < 0)
        goto fail;
    PyModule_AddIntConstant(m, "WORLD", MBD_WORLD);
    PyModule_AddIntConstant(m, "OK", MBD_OK);
    PyModule_AddIntConstant(m, "WARNING", MBD_WARNING);
    return m;
fail:
    Py_DECREF(m);
    return NULL;
}
