/*
 * _core_sim.h - mbd.Simulation: mbd_sim (mbd_sim.h) with Python control and log callbacks.
 * Included once by _core.c, after the Model type.
 *
 * The simulation owns its state (t, q, qd) in C buffers; the callbacks get copies of the
 * stage's q and qd and a fresh tau array, so nothing a callback keeps can point into the
 * library's buffers. An exception in a callback stops the run and is raised by step()/run()
 * once the library has returned; mbd.StopSimulation stops it without an error.
 */

typedef struct SimObject {
    PyObject_HEAD
    ModelObject *model;      /* strong reference: the model must outlive the simulation */
    mbd_sim *sim;
    PyObject *control, *log; /* callables or NULL */
    int nq, nv, max_loads;
    double t;
    double *q, *qd;
    int stopped, running;
    PyObject *exc_type, *exc_value, *exc_tb;   /* pending exception of a callback */
    /* recording of run(record=True): rows of 1 + nq + nv doubles */
    int recording;
    double *rec;
    size_t rec_rows, rec_cap;
} SimObject;

static PyTypeObject SimType;

static void sim_store_exception(SimObject *s)
{
    if (PyErr_ExceptionMatches(StopSimulation)) {
        PyErr_Clear();
        s->stopped = 1;
        return;
    }
    if (!s->exc_type)
        PyErr_Fetch(&s->exc_type, &s->exc_value, &s->exc_tb);
    else
        PyErr_Clear();
}

static int sim_control(void *user, double t, const double *q, const double *qd, double *tau,
                       mbd_load *loads, int *nloads)
{
    SimObject *s = user;
    if (s->exc_type || s->stopped)
        return 1;
    if (!s->control)
        return 0;
    PyObject *qa = new_vector(s->nq, q), *qda = new_vector(s->nv, qd);
    PyObject *ta = new_vector(s->nv, tau);
    PyObject *r = NULL;
    if (qa && qda && ta)
        r = PyObject_CallFunction(s->control, "dOOO", t, qa, qda, ta);
    int stop = 0;
    if (!r) {
        sim_store_exception(s);
        stop = 1;
    } else {
        memcpy(tau, PyArray_DATA((PyArrayObject *)ta), (size_t)s->nv * sizeof *tau);
        if (r != Py_None) {
            lin l;
            if (lin_get(r, (PyObject *)s->model, &l) < 0) {
                sim_store_exception(s);
                stop = 1;
            } else if (l.batched || l.count > s->max_loads) {
                PyErr_Format(PyExc_ValueError,
                             "control returned %d loads; max_loads is %d (a 1-D sequence)",
                             l.count, s->max_loads);
                sim_store_exception(s);
                stop = 1;
            } else {
                if (l.count > 0)
                    memcpy(loads, l.p, (size_t)l.count * sizeof *loads);
                *nloads = l.count;
            }
            lin_release(&l);
        }
    }
    Py_XDECREF(r);
    Py_XDECREF(qa);
    Py_XDECREF(qda);
    Py_XDECREF(ta);
    return stop;
}

static int sim_record(SimObject *s, double t, const double *q, const double *qd)
{
    const size_t w = 1 + (size_t)s->nq + (size_t)s->nv;
    if (s->rec_rows == s->rec_cap) {
        size_t cap = s->rec_cap ? 2 * s->rec_cap : 256;
        double *p = PyMem_Realloc(s->rec, cap * w * sizeof *p);
        if (!p) {
            PyErr_NoMemory();
            return -1;
        }
        s->rec = p;
        s->rec_cap = cap;
    }
    double *row = s->rec + s->rec_rows * w;
    row[0] = t;
    memcpy(row + 1, q, (size_t)s->nq * sizeof *q);
    memcpy(row + 1 + s->nq, qd, (size_t)s->nv * sizeof *qd);
    s->rec_rows++;
    return 0;
}

static int sim_log(void *user, double t, const double *q, const double *qd)
{
    SimObject *s = user;
    if (s->exc_type || s->stopped)
        return 1;
    if (s->recording && sim_record(s, t, q, qd) < 0) {
        sim_store_exception(s);
        return 1;
    }
    if (!s->log)
        return 0;
    PyObject *qa = new_vector(s->nq, q), *qda = new_vector(s->nv, qd);
    PyObject *r = qa && qda ? PyObject_CallFunction(s->log, "dOO", t, qa, qda) : NULL;
    Py_XDECREF(qa);
    Py_XDECREF(qda);
    if (!r) {
        sim_store_exception(s);
        return 1;
    }
    Py_DECREF(r);
    return 0;
}

static int Sim_init(SimObject *self, PyObject *args, PyObject *kw)
{
    static char *names[] = {"model", "integrator", "dt", "rtol", "atol", "dt_min", "dt_max",
                            "max_loads", "control", "log", NULL};
    mbd_sim_options o = mbd_sim_default_options();
    PyObject *model, *integ = NULL, *control = Py_None, *log = Py_None;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "O!|OdddddiOO", names, &ModelType, &model,
                                     &integ, &o.dt, &o.rtol, &o.atol, &o.dt_min, &o.dt_max,
                                     &o.max_loads, &control, &log))
        return -1;
    if (self->sim) {
        PyErr_SetString(PyExc_RuntimeError, "Simulation is already initialised");
        return -1;
    }
    if (integ && integ != Py_None) {
        static const char *const kinds[] = {"semi_implicit_euler", "rk4", "dopri5"};
        int found = -1;
        for (int i = 0; i < 3; i++)
            if (PyUnicode_Check(integ) && PyUnicode_CompareWithASCIIString(integ, kinds[i]) == 0)
                found = i;
        if (found < 0) {
            PyErr_SetString(PyExc_ValueError,
                            "integrator must be 'semi_implicit_euler', 'rk4' or 'dopri5'");
            return -1;
        }
        o.integrator = (mbd_integrator)found;
    }
    if ((control != Py_None && !PyCallable_Check(control)) ||
        (log != Py_None && !PyCallable_Check(log))) {
        PyErr_SetString(PyExc_TypeError, "control and log must be callables or None");
        return -1;
    }
    ModelObject *mo = (ModelObject *)model;
    if (!model_data(mo))   /* raises if not finalised */
        return -1;
    o.control = control != Py_None ? sim_control : NULL;
    o.log = sim_log;
    o.user = self;
    self->sim = mbd_sim_create(mo->m, &o);
    if (!self->sim) {
        raise_status(MBD_ERR_ARGUMENT, "Simulation");
        return -1;
    }
    Py_INCREF(mo);
    self->model = mo;
    self->nq = mo->nq;
    self->nv = mo->nv;
    self->max_loads = o.max_loads;
    if (control != Py_None) {
        Py_INCREF(control);
        self->control = control;
    }
    if (log != Py_None) {
        Py_INCREF(log);
        self->log = log;
    }
    self->q = PyMem_Calloc((size_t)(self->nq + 1), sizeof(double));
    self->qd = PyMem_Calloc((size_t)(self->nv + 1), sizeof(double));
    if (!self->q || !self->qd) {
        PyErr_NoMemory();
        return -1;
    }
    mbd_neutral_configuration(mo->m, self->q);
    return 0;
}

static int Sim_traverse(SimObject *self, visitproc visit, void *arg)
{
    Py_VISIT(self->model);
    Py_VISIT(self->control);
    Py_VISIT(self->log);
    return 0;
}

static int Sim_clear(SimObject *self)
{
    Py_CLEAR(self->control);
    Py_CLEAR(self->log);
    return 0;
}

static void Sim_dealloc(SimObject *self)
{
    PyObject_GC_UnTrack(self);
    mbd_sim_free(self->sim);
    self->sim = NULL;
    Sim_clear(self);
    Py_CLEAR(self->model);
    Py_CLEAR(self->exc_type);
    Py_CLEAR(self->exc_value);
    Py_CLEAR(self->exc_tb);
    PyMem_Free(self->q);
    PyMem_Free(self->qd);
    PyMem_Free(self->rec);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static int sim_ready(SimObject *self)
{
    if (!self->sim) {
        PyErr_SetString(PyExc_RuntimeError, "Simulation is not initialised");
        return -1;
    }
    if (self->running) {
        PyErr_SetString(PyExc_RuntimeError, "the simulation is running (called from its callback)");
        return -1;
    }
    return 0;
}

static PyObject *Sim_reset(SimObject *self, PyObject *args, PyObject *kw)
{
    static char *names[] = {"q", "qd", "t", NULL};
    PyObject *q, *qd = Py_None;
    double t = 0.0;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "O|Od", names, &q, &qd, &t) || sim_ready(self))
        return NULL;
    vin vq, vqd;
    if (vin_get(q, self->nq, "q", "nq", 1, &vq))
        return NULL;
    if (vin_get(qd != Py_None ? qd : NULL, self->nv, "qd", "nv", 0, &vqd)) {
        vin_release(&vq);
        return NULL;
    }
    if (vq.batched || vqd.batched) {
        vin_release(&vq);
        vin_release(&vqd);
        PyErr_SetString(PyExc_ValueError, "reset() takes one state: q (nq,), qd (nv,)");
        return NULL;
    }
    memcpy(self->q, vq.p, (size_t)self->nq * sizeof(double));
    if (vqd.p)
        memcpy(self->qd, vqd.p, (size_t)self->nv * sizeof(double));
    else
        memset(self->qd, 0, (size_t)self->nv * sizeof(double));
    self->t = t;
    self->stopped = 0;
    vin_release(&vq);
    vin_release(&vqd);
    Py_RETURN_NONE;
}

/* After a library call: the pending callback exception, else the status. */
static int sim_after(SimObject *self, int st)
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
    if (st == MBD_SIM_STOPPED)
        self->stopped = 1;
    return 0;
}

static PyObject *Sim_step(SimObject *self, PyObject *unused)
{
    (void)unused;
    if (sim_ready(self))
        return NULL;
    double dt = 0.0;
    self->stopped = 0;
    self->running = 1;
    int st = mbd_sim_step(self->sim, &self->t, self->q, self->qd, &dt);
    if (sim_after(self, st))
        return NULL;
    return PyFloat_FromDouble(dt);
}

static PyObject *Sim_run(SimObject *self, PyObject *args, PyObject *kw)
{
    static char *names[] = {"t_end", "record", NULL};
    double t_end;
    int record = 0;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "d|p", names, &t_end, &record) || sim_ready(self))
        return NULL;
    self->stopped = 0;
    self->recording = record;
    self->rec_rows = 0;
    if (record && sim_record(self, self->t, self->q, self->qd) < 0)
        return NULL;
    self->running = 1;
    int st = mbd_sim_run(self->sim, &self->t, t_end, self->q, self->qd);
    self->recording = 0;
    if (sim_after(self, st))
        return NULL;
    if (!record)
        Py_RETURN_NONE;
    const npy_intp n = (npy_intp)self->rec_rows, w = 1 + self->nq + self->nv;
    npy_intp dq[2] = {n, self->nq}, dv[2] = {n, self->nv};
    PyArrayObject *T = (PyArrayObject *)PyArray_SimpleNew(1, &dq[0], NPY_DOUBLE);
    PyArrayObject *Q = (PyArrayObject *)PyArray_SimpleNew(2, dq, NPY_DOUBLE);
    PyArrayObject *V = (PyArrayObject *)PyArray_SimpleNew(2, dv, NPY_DOUBLE);
    if (!T || !Q || !V) {
        Py_XDECREF(T);
        Py_XDECREF(Q);
        Py_XDECREF(V);
        return NULL;
    }
    double *pt = PyArray_DATA(T), *pq = PyArray_DATA(Q), *pv = PyArray_DATA(V);
    for (npy_intp k = 0; k < n; k++) {
        const double *row = self->rec + k * w;
        pt[k] = row[0];
        memcpy(pq + k * self->nq, row + 1, (size_t)self->nq * sizeof(double));
        memcpy(pv + k * self->nv, row + 1 + self->nq, (size_t)self->nv * sizeof(double));
    }
    return Py_BuildValue("(NNN)", T, Q, V);
}

static PyObject *Sim_get_t(SimObject *self, void *c)
{
    (void)c;
    return PyFloat_FromDouble(self->t);
}
static PyObject *Sim_get_q(SimObject *self, void *c)
{
    (void)c;
    return self->q ? new_vector(self->nq, self->q) : PyErr_Format(PyExc_RuntimeError, "not initialised");
}
static PyObject *Sim_get_qd(SimObject *self, void *c)
{
    (void)c;
    return self->qd ? new_vector(self->nv, self->qd) : PyErr_Format(PyExc_RuntimeError, "not initialised");
}
static PyObject *Sim_get_stopped(SimObject *self, void *c)
{
    (void)c;
    return PyBool_FromLong(self->stopped);
}
static PyObject *Sim_get_model(SimObject *self, void *c)
{
    (void)c;
    PyObject *m = self->model ? (PyObject *)self->model : Py_None;
    Py_INCREF(m);
    return m;
}
static PyObject *Sim_get_stats(SimObject *self, void *c)
{
    (void)c;
    long steps = 0, rejected = 0, evals = 0;
    if (self->sim)
        mbd_sim_stats(self->sim, &steps, &rejected, &evals);
    return Py_BuildValue("{s:l,s:l,s:l}", "steps", steps, "rejected", rejected, "evaluations",
                         evals);
}

static PyMethodDef Sim_methods[] = {
    {"reset", (PyCFunction)(void (*)(void))Sim_reset, METH_VARARGS | METH_KEYWORDS,
     "reset(q, qd=None, t=0.0)\n\nSets the state (one state: q (nq,), qd (nv,), None for "
     "zero)."},
    {"step", (PyCFunction)Sim_step, METH_NOARGS,
     "step() -> dt_used\n\nOne step (DOPRI5: one accepted step) from the current state "
     "(mbd_sim_step)."},
    {"run", (PyCFunction)(void (*)(void))Sim_run, METH_VARARGS | METH_KEYWORDS,
     "run(t_end, record=False) -> None or (t, q, qd)\n\nSteps until t_end, the last step "
     "shortened to land on it (mbd_sim_run). With\nrecord=True returns the initial state and "
     "the state after every step: t (K,),\nq (K, nq), qd (K, nv). A callback that raises "
     "mbd.StopSimulation ends the run early\n(then .stopped is True); any other exception "
     "ends it and propagates."},
    {NULL, NULL, 0, NULL}};

static PyGetSetDef Sim_getset[] = {
    {"t", (getter)Sim_get_t, NULL, "current time [s]", NULL},
    {"q", (getter)Sim_get_q, NULL, "current coordinates (a copy, (nq,))", NULL},
    {"qd", (getter)Sim_get_qd, NULL, "current velocities (a copy, (nv,))", NULL},
    {"stopped", (getter)Sim_get_stopped, NULL, "whether the last step/run was stopped by a "
     "callback", NULL},
    {"model", (getter)Sim_get_model, NULL, "the model", NULL},
    {"stats", (getter)Sim_get_stats, NULL, "steps, rejected steps and forward-dynamics "
     "evaluations so far (mbd_sim_stats)", NULL},
    {NULL, NULL, NULL, NULL, NULL}};

static PyTypeObject SimType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "mbd.Simulation",
    .tp_basicsize = sizeof(SimObject),
    .tp_dealloc = (destructor)Sim_dealloc,
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_BASETYPE | Py_TPFLAGS_HAVE_GC,
    .tp_traverse = (traverseproc)Sim_traverse,
    .tp_clear = (inquiry)Sim_clear,
    .tp_doc = "Simulation(model, integrator='rk4', dt=1e-3, rtol=1e-8, atol=1e-10,\n"
              "           dt_min=1e-12, dt_max=0.1, max_loads=16, control=None, log=None)\n\n"
              "Time integration of a finalised model (mbd_sim.h) by forward dynamics (ABA).\n"
              "integrator: 'semi_implicit_euler', 'rk4' or 'dopri5' (adaptive).\n"
              "control(t, q, qd, tau) is called at every step and stage: it fills tau (nv,\n"
              "zeroed) in place and returns None or the loads to apply (a sequence of\n"
              "mbd.Load or a load_dtype array of at most max_loads). log(t, q, qd) is called\n"
              "after every accepted step. Either may raise mbd.StopSimulation to stop.\n"
              "The state starts at the neutral configuration, at rest, t = 0 (see reset).",
    .tp_methods = Sim_methods,
    .tp_getset = Sim_getset,
    .tp_init = (initproc)Sim_init,
    .tp_new = PyType_GenericNew,
};
