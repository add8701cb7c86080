/*
 * _core_toolkit.h - part of _core.c: the Model methods over mbd_toolkit.h (frames,
 * Jacobians, joint friction, actuators) and the numpy dtypes of its structs.
 *
 * The state queries take one state or a batch like the kinematic queries of _core.c; a
 * Jacobian's convention is axes= 'world', 'local' or 'local_world_aligned' (MBD_REF_WORLD,
 * MBD_REF_LOCAL, MBD_REF_LOCAL_WORLD_ALIGNED).
 */

static PyArray_Descr *friction_descr;         /* mbd_friction_params */
static PyArray_Descr *actuator_descr;         /* mbd_actuator */
static PyArray_Descr *actuator_output_descr;  /* mbd_actuator_output */

static PyArray_Descr *make_struct_descr(PyObject *spec)
{
    if (!spec)
        return NULL;
    PyArray_Descr *descr = NULL;
    int ok = PyArray_DescrConverter(spec, &descr);
    Py_DECREF(spec);
    return ok ? descr : NULL;
}

#define OFF(type, field) (Py_ssize_t)offsetof(type, field)
static int make_toolkit_descrs(void)
{
    friction_descr = make_struct_descr(Py_BuildValue(
        "{s:[ssssss],s:[ssssss],s:[nnnnnn],s:n}", "names", "viscous", "coulomb",
        "smoothing_velocity", "load_coefficient", "bearing_radius", "moment_arm", "formats",
        "f8", "f8", "f8", "f8", "f8", "f8", "offsets", OFF(mbd_friction_params, viscous),
        OFF(mbd_friction_params, coulomb), OFF(mbd_friction_params, smoothing_velocity),
        OFF(mbd_friction_params, load_coefficient), OFF(mbd_friction_params, bearing_radius),
        OFF(mbd_friction_params, moment_arm), "itemsize",
        (Py_ssize_t)sizeof(mbd_friction_params)));
    actuator_descr = make_struct_descr(Py_BuildValue(
        "{s:[sssss],s:[sssss],s:[nnnnn],s:n}", "names", "gear_ratio", "motor_constant",
        "resistance", "rotor_inertia", "count", "formats", "f8", "f8", "f8", "f8", "i4",
        "offsets", OFF(mbd_actuator, gear_ratio), OFF(mbd_actuator, motor_constant),
        OFF(mbd_actuator, resistance), OFF(mbd_actuator, rotor_inertia),
        OFF(mbd_actuator, count), "itemsize", (Py_ssize_t)sizeof(mbd_actuator)));
    actuator_output_descr = make_struct_descr(Py_BuildValue(
        "{s:[sssss],s:[sssss],s:[nnnnn],s:n}", "names", "motor_torque", "current", "voltage",
        "power", "copper_loss", "formats", "f8", "f8", "f8", "f8", "f8", "offsets",
        OFF(mbd_actuator_output, motor_torque), OFF(mbd_actuator_output, current),
        OFF(mbd_actuator_output, voltage), OFF(mbd_actuator_output, power),
        OFF(mbd_actuator_output, copper_loss), "itemsize",
        (Py_ssize_t)sizeof(mbd_actuator_output)));
    return friction_descr && actuator_descr && actuator_output_descr ? 0 : -1;
}
#undef OFF

/* A struct array argument of exactly n items of descr (C-contiguous copy when needed). */
static PyArrayObject *get_structs(PyObject *obj, PyArray_Descr *descr, npy_intp n,
                                  const char *name, const char *dtname)
{
    if (!PyArray_Check(obj) || !PyArray_EquivTypes(PyArray_DESCR((PyArrayObject *)obj), descr)) {
        PyErr_Format(PyExc_TypeError, "%s must be an array of mbd.%s", name, dtname);
        return NULL;
    }
    PyArrayObject *a = (PyArrayObject *)obj;
    if (PyArray_NDIM(a) != 1 || PyArray_DIM(a, 0) != n) {
        PyErr_Format(PyExc_ValueError, "%s must have shape (%ld,)", name, (long)n);
        return NULL;
    }
    Py_INCREF(descr);
    return (PyArrayObject *)PyArray_FromArray(a, descr, NPY_ARRAY_CARRAY_RO);
}

/* A frame argument: an id (int) or a name (str). */
static int get_frame(ModelObject *self, PyObject *obj, int *frame)
{
    if (PyUnicode_Check(obj)) {
        const char *s = PyUnicode_AsUTF8(obj);
        if (!s)
            return -1;
        int id = mbd_model_find_frame(self->m, s);
        if (id < 0) {
            PyErr_Format(PyExc_KeyError, "no frame named '%s'", s);
            return -1;
        }
        *frame = id;
        return 0;
    }
    return get_int(obj, "frame", frame);
}

/* axes of a Jacobian: 'world', 'local', 'local_world_aligned' or 0, 1, 2 */
static int get_ref(PyObject *obj, mbd_reference_frame *ref)
{
    static const char *const names[] = {"world", "local", "local_world_aligned"};
    *ref = MBD_REF_WORLD;
    if (!obj)
        return 0;
    for (int i = 0; i < 3; i++)
        if ((PyUnicode_Check(obj) && PyUnicode_CompareWithASCIIString(obj, names[i]) == 0) ||
            (PyLong_Check(obj) && PyLong_AsLong(obj) == i)) {
            *ref = (mbd_reference_frame)i;
            return 0;
        }
    if (PyErr_Occurred())
        return -1;
    PyErr_SetString(PyExc_ValueError, "axes must be 'world', 'local' or 'local_world_aligned'");
    return -1;
}

/* -- frames -- */

/* _add_frame(body, pos, tait_bryan, name) -> id */
static PyObject *Model_add_frame(ModelObject *self, PyObject *args)
{
    PyObject *body_obj, *pos_obj, *tb_obj, *name_obj;
    if (!PyArg_ParseTuple(args, "OOOO", &body_obj, &pos_obj, &tb_obj, &name_obj))
        return NULL;
    int body;
    double pos[3], tb[3];
    const char *name = NULL;
    if (get_body(self, body_obj, "body", &body) ||
        (pos_obj != Py_None && get_fixed(pos_obj, 3, "pos", pos)) ||
        (tb_obj != Py_None && get_fixed(tb_obj, 3, "tait_bryan", tb)) ||
        (name_obj != Py_None && !(name = PyUnicode_AsUTF8(name_obj))))
        return NULL;
    int id = -1;
    int st = mbd_model_add_frame(self->m, body, pos_obj != Py_None ? pos : NULL,
                                 tb_obj != Py_None ? tb : NULL, name, &id);
    if (st < 0)
        return raise_status(st, NULL);
    return PyLong_FromLong(id);
}

static PyObject *Model_get_frame_names(ModelObject *self, void *c)
{
    (void)c;
    const int n = mbd_model_frame_count(self->m);
    PyObject *t = PyTuple_New(n > 0 ? n : 0);
    for (int i = 0; t && i < n; i++) {
        const char *s = mbd_frame_name(self->m, i);
        PyObject *u = PyUnicode_FromString(s ? s : "");
        if (!u) {
            Py_CLEAR(t);
            break;
        }
        PyTuple_SET_ITEM(t, i, u);
    }
    return t;
}

static PyObject *Model_find_frame(ModelObject *self, PyObject *arg)
{
    const char *s = PyUnicode_Check(arg) ? PyUnicode_AsUTF8(arg) : NULL;
    if (!s) {
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_TypeError, "find_frame() takes a frame name (str)");
        return NULL;
    }
    return PyLong_FromLong(mbd_model_find_frame(self->m, s));
}

/* frame_placement(frame) -> (body, R, p) */
static PyObject *Model_frame_placement(ModelObject *self, PyObject *arg)
{
    int frame;
    if (get_frame(self, arg, &frame))
        return NULL;
    double R[9], p[3];
    int st = mbd_frame_placement(self->m, frame, R, p);
    if (st < 0)
        return raise_status(st, NULL);
    return Py_BuildValue("(iNN)", mbd_frame_body(self->m, frame), new_matrix(3, 3, R),
                         new_vector(3, p));
}

/* -- state queries of frames and points -- */

enum tk_query {
    TK_POSE, TK_FJAC, TK_PJAC, TK_FJDOT, TK_PJDOT, TK_BIAS, TK_FVEL, TK_FACC, TK_CACC, TK_COMJ
};

static PyObject *tk_common(ModelObject *self, PyObject *const *args, Py_ssize_t nargs,
                           PyObject *kwnames, enum tk_query kind)
{
    static const char *const n_pose[] = {"frame", "q"};
    static const char *const n_fjac[] = {"frame", "q", "axes"};
    static const char *const n_pjac[] = {"body", "point", "q", "axes"};
    static const char *const n_fjdot[] = {"frame", "q", "qd", "axes"};
    static const char *const n_pjdot[] = {"body", "point", "q", "qd", "axes"};
    static const char *const n_facc[] = {"frame", "q", "qd", "qdd", "axes"};
    static const char *const n_comj[] = {"q"};
    static const char *const fnames[] = {
        "frame_pose", "frame_jacobian", "point_jacobian", "frame_jacobian_dot_qd",
        "point_jacobian_dot_qd", "frame_classical_bias", "frame_velocity",
        "frame_acceleration", "frame_classical_acceleration", "center_of_mass_jacobian"};
    PyObject *a[5] = {NULL, NULL, NULL, NULL, NULL};
    PyObject *id_obj = NULL, *point_obj = NULL, *q = NULL, *qd = NULL, *qdd = NULL,
             *axes_obj = NULL;
    int rc;
    switch (kind) {
    case TK_POSE:
        rc = parse_args(fnames[kind], args, nargs, kwnames, n_pose, 2, 2, a);
        id_obj = a[0], q = a[1];
        break;
    case TK_FJAC:
        rc = parse_args(fnames[kind], args, nargs, kwnames, n_fjac, 3, 2, a);
        id_obj = a[0], q = a[1], axes_obj = a[2];
        break;
    case TK_PJAC:
        rc = parse_args(fnames[kind], args, nargs, kwnames, n_pjac, 4, 3, a);
        id_obj = a[0], point_obj = a[1], q = a[2], axes_obj = a[3];
        break;
    case TK_FJDOT:
    case TK_BIAS:
    case TK_FVEL:
        rc = parse_args(fnames[kind], args, nargs, kwnames, n_fjdot, 4,
                        kind == TK_FVEL ? 2 : 3, a);
        id_obj = a[0], q = a[1], qd = a[2], axes_obj = a[3];
        break;
    case TK_PJDOT:
        rc = parse_args(fnames[kind], args, nargs, kwnames, n_pjdot, 5, 4, a);
        id_obj = a[0], point_obj = a[1], q = a[2], qd = a[3], axes_obj = a[4];
        break;
    case TK_FACC:
    case TK_CACC:
        rc = parse_args(fnames[kind], args, nargs, kwnames, n_facc, 5, 2, a);
        id_obj = a[0], q = a[1], qd = a[2], qdd = a[3], axes_obj = a[4];
        break;
    default:
        rc = parse_args(fnames[kind], args, nargs, kwnames, n_comj, 1, 1, a);
        q = a[0];
        break;
    }
    if (rc)
        return NULL;
    int id = 0;
    mbd_reference_frame ref = MBD_REF_WORLD;
    mbd_axes axes = MBD_AXES_WORLD;
    if (id_obj && (kind == TK_PJAC || kind == TK_PJDOT ? get_body(self, id_obj, "body", &id)
                                                       : get_frame(self, id_obj, &id)))
        return NULL;
    if (kind == TK_BIAS || kind == TK_CACC ? get_axes(axes_obj, &axes)
                                           : get_ref(axes_obj, &ref))
        return NULL;
    mbd_data *d = model_data(self);
    state_args s;
    if (!d || state_get(self, q, qd, qdd, "qdd", NULL, 0, &s))
        return NULL;
    PyObject *result = NULL;
    PyArrayObject *o1 = NULL, *o2 = NULL;
    double point[3] = {0.0, 0.0, 0.0};
    if (point_obj && get_fixed(point_obj, 3, "point", point))
        goto done;
    const npy_intp nv = self->nv;
    const npy_intp i33[2] = {3, 3}, i3 = 3, i6 = 6, j6[2] = {6, nv}, j3[2] = {3, nv};
    switch (kind) {
    case TK_POSE:
        o1 = out_get(NULL, s.batched, s.N, 2, i33, "R");
        o2 = out_get(NULL, s.batched, s.N, 1, &i3, "p");
        break;
    case TK_FJAC:
    case TK_PJAC:
        o1 = out_get(NULL, s.batched, s.N, 2, j6, "J");
        break;
    case TK_FJDOT:
    case TK_PJDOT:
        o1 = out_get(NULL, s.batched, s.N, 1, &i6, "jdot_qd");
        o2 = out_get(NULL, s.batched, s.N, 1, &i6, "velocity");
        break;
    case TK_COMJ:
        o1 = out_get(NULL, s.batched, s.N, 1, &i3, "com");
        o2 = out_get(NULL, s.batched, s.N, 2, j3, "Jc");
        break;
    default:
        o1 = out_get(NULL, s.batched, s.N, 1, &i6, "out");
        break;
    }
    if (!o1 || ((kind == TK_POSE || kind == TK_FJDOT || kind == TK_PJDOT || kind == TK_COMJ) &&
                !o2))
        goto done;
    double *r1 = (double *)PyArray_DATA(o1);
    double *r2 = o2 ? (double *)PyArray_DATA(o2) : NULL;
    const npy_intp n1 = PyArray_SIZE(o1) / s.N, n2 = o2 ? PyArray_SIZE(o2) / s.N : 0;
    outcome oc;
    outcome_init(&oc);
    held hold;
    const npy_intp n_run = outcome_hold(&oc, self, s.batched, s.N, &hold);
    for (npy_intp k = 0; k < n_run; k++) {
        const double *qk = vin_row(&s.q, k), *qdk = vin_row(&s.qd, k);
        double *a1 = r1 + k * n1, *a2 = r2 ? r2 + k * n2 : NULL;
        int st = MBD_OK;
        if (kind == TK_POSE || kind == TK_FVEL || kind == TK_FACC || kind == TK_CACC)
            st = mbd_kinematics(self->m, d, qk, qdk, vin_row(&s.x, k));
        if (outcome_add(&oc, st, k))
            break;
        switch (kind) {
        case TK_POSE:
            st = mbd_frame_pose(self->m, d, id, a1, a2);
            break;
        case TK_FJAC:
            st = mbd_frame_jacobian(self->m, d, qk, id, ref, a1);
            break;
        case TK_PJAC:
            st = mbd_point_jacobian(self->m, d, qk, id, point, ref, a1);
            break;
        case TK_FJDOT:
            st = mbd_frame_jacobian_dot_qd(self->m, d, qk, qdk, id, ref, a1, a2);
            break;
        case TK_PJDOT:
            st = mbd_point_jacobian_dot_qd(self->m, d, qk, qdk, id, point, ref, a1, a2);
            break;
        case TK_BIAS:
            st = mbd_frame_classical_bias(self->m, d, qk, qdk, id, axes, a1);
            break;
        case TK_FVEL:
            st = mbd_frame_velocity(self->m, d, id, ref, a1);
            break;
        case TK_FACC:
            st = mbd_frame_acceleration(self->m, d, id, ref, a1);
            break;
        case TK_CACC:
            st = mbd_frame_classical_acceleration(self->m, d, id, axes, a1);
            break;
        default:
            st = mbd_center_of_mass_jacobian(self->m, d, qk, a1, a2);
            break;
        }
        if (outcome_add(&oc, st, k))
            break;
    }
    outcome_release(&hold);
    if (outcome_finish(&oc, s.batched))
        goto done;
    if (o2)
        result = PyTuple_Pack(2, (PyObject *)o1, (PyObject *)o2);
    else {
        result = (PyObject *)o1;
        o1 = NULL;
    }
done:
    Py_XDECREF(o1);
    Py_XDECREF(o2);
    state_release(&s);
    return result;
}

#define TK_METHOD(fn, kind)                                                                   \
    static PyObject *Model_##fn(ModelObject *self, PyObject *const *args, Py_ssize_t nargs,    \
                                PyObject *kwnames)                                            \
    {                                                                                         \
        return tk_common(self, args, nargs, kwnames, kind);                                   \
    }
TK_METHOD(frame_pose, TK_POSE)
TK_METHOD(frame_jacobian, TK_FJAC)
TK_METHOD(point_jacobian, TK_PJAC)
TK_METHOD(frame_jacobian_dot_qd, TK_FJDOT)
TK_METHOD(point_jacobian_dot_qd, TK_PJDOT)
TK_METHOD(frame_classical_bias, TK_BIAS)
TK_METHOD(frame_velocity, TK_FVEL)
TK_METHOD(frame_acceleration, TK_FACC)
TK_METHOD(frame_classical_acceleration, TK_CACC)
TK_METHOD(center_of_mass_jacobian, TK_COMJ)

/* -- friction and actuators -- */

static PyObject *Model_friction_params(ModelObject *self, PyObject *const *args,
                                       Py_ssize_t nargs, PyObject *kwnames)
{
    static const char *const names[] = {"smoothing_velocity"};
    PyObject *a[1];
    double vs = 0.0;
    if (parse_args("friction_params", args, nargs, kwnames, names, 1, 0, a) ||
        (a[0] && get_double(a[0], "smoothing_velocity", &vs)) || !model_data(self))
        return NULL;
    npy_intp n = self->nbody;
    Py_INCREF(friction_descr);
    PyArrayObject *p = (PyArrayObject *)PyArray_Zeros(1, &n, friction_descr, 0);
    if (!p)
        return NULL;
    int st = mbd_friction_params_from_model(self->m, vs, PyArray_DATA(p));
    if (st < 0) {
        Py_DECREF(p);
        return raise_status(st, NULL);
    }
    return (PyObject *)p;
}

/* joint_friction(qd, params, q=None, qdd=None, loads=None), joint_normal_load(body, params,
 * q, qd=None, qdd=None, loads=None), forward_dynamics_friction(q, qd, tau, params, loads) */
enum fr_kind { FR_TAU, FR_LOAD, FR_FD };

static PyObject *fr_common(ModelObject *self, PyObject *const *args, Py_ssize_t nargs,
                           PyObject *kwnames, enum fr_kind kind)
{
    static const char *const n_tau[] = {"qd", "params", "q", "qdd", "loads"};
    static const char *const n_load[] = {"body", "params", "q", "qd", "qdd", "loads"};
    static const char *const n_fd[] = {"q", "qd", "params", "tau", "loads"};
    PyObject *a[6] = {NULL, NULL, NULL, NULL, NULL, NULL};
    PyObject *q, *qd, *x, *params_obj, *loads;
    int body = 0, rc;
    if (kind == FR_TAU) {
        rc = parse_args("joint_friction", args, nargs, kwnames, n_tau, 5, 2, a);
        qd = a[0], params_obj = a[1], q = a[2], x = a[3], loads = a[4];
    } else if (kind == FR_LOAD) {
        rc = parse_args("joint_normal_load", args, nargs, kwnames, n_load, 6, 3, a);
        params_obj = a[1], q = a[2], qd = a[3], x = a[4], loads = a[5];
    } else {
        rc = parse_args("forward_dynamics_friction", args, nargs, kwnames, n_fd, 5, 3, a);
        q = a[0], qd = a[1], params_obj = a[2], x = a[3], loads = a[4];
    }
    if (rc || (kind == FR_LOAD && get_body(self, a[0], "body", &body)))
        return NULL;
    mbd_data *d = model_data(self);
    if (!d)
        return NULL;
    PyArrayObject *params = get_structs(params_obj, friction_descr, self->nbody, "params",
                                        "friction_dtype");
    if (!params)
        return NULL;
    const mbd_friction_params *pp = PyArray_DATA(params);
    int needs_wrench = kind == FR_LOAD;
    for (int i = 0; i < self->nbody && kind == FR_TAU; i++)
        if (pp[i].load_coefficient != 0.0)
            needs_wrench = 1;
    if (kind == FR_TAU && !q && needs_wrench) {
        Py_DECREF(params);
        PyErr_SetString(PyExc_ValueError,
                        "joint_friction: a load_coefficient is nonzero: give q (and qdd, "
                        "loads) for the joint wrenches the normal loads come from");
        return NULL;
    }
    state_args s;
    /* joint_friction without q: the rates alone (q_dummy keeps state_get's q optional) */
    memset(&s, 0, sizeof s);
    if (kind == FR_TAU && !q) {
        if (vin_get(qd, self->nv, "qd", "nv", 1, &s.qd)) {
            Py_DECREF(params);
            return NULL;
        }
        s.N = s.qd.n;
        s.batched = s.qd.batched;
    } else if (state_get(self, q, qd, x, kind == FR_FD ? "tau" : "qdd", loads, 1, &s)) {
        Py_DECREF(params);
        return NULL;
    }
    PyObject *result = NULL;
    double *zero = NULL;
    const npy_intp nv = self->nv;
    PyArrayObject *out = kind == FR_LOAD ? out_get(NULL, s.batched, s.N, 0, NULL, "out")
                                         : out_get(NULL, s.batched, s.N, 1, &nv, "out");
    if (!out)
        goto done;
    if (!s.qd.p || (kind == FR_FD && !s.x.p)) {
        if (!(zero = PyMem_Calloc((size_t)(nv > 0 ? nv : 1), sizeof *zero))) {
            PyErr_NoMemory();
            goto done;
        }
    }
    double *r = (double *)PyArray_DATA(out);
    double *tau_scratch = PyMem_Malloc((size_t)(nv > 0 ? nv : 1) * sizeof *tau_scratch);
    if (!tau_scratch) {
        PyErr_NoMemory();
        goto done;
    }
    outcome oc;
    outcome_init(&oc);
    held hold;
    const npy_intp n_run = outcome_hold(&oc, self, s.batched, s.N, &hold);
    for (npy_intp k = 0; k < n_run; k++) {
        const double *qk = vin_row(&s.q, k), *xk = vin_row(&s.x, k);
        const double *qdk = s.qd.p ? vin_row(&s.qd, k) : zero;
        const mbd_load *lk = lin_row(&s.loads, k);
        int st = MBD_OK;
        if (kind == FR_FD) {
            st = mbd_forward_dynamics_friction(self->m, d, qk, qdk, xk ? xk : zero, lk,
                                               s.loads.count, pp, r + k * nv);
        } else {
            if (qk)
                st = mbd_inverse_dynamics(self->m, d, qk, qdk, xk, lk, s.loads.count,
                                          tau_scratch);
            if (outcome_add(&oc, st, k))
                break;
            st = kind == FR_TAU ? mbd_joint_friction(self->m, d, qdk, pp,
                                                     r + k * nv)
                                : mbd_joint_normal_load(self->m, d, body, pp + body, r + k);
        }
        if (outcome_add(&oc, st, k))
            break;
    }
    outcome_release(&hold);
    PyMem_Free(tau_scratch);
    if (outcome_finish(&oc, s.batched))
        goto done;
    if (kind == FR_LOAD && !s.batched) {
        result = PyFloat_FromDouble(r[0]);
    } else {
        result = (PyObject *)out;
        out = NULL;
    }
done:
    Py_XDECREF(out);
    PyMem_Free(zero);
    Py_DECREF(params);
    state_release(&s);
    return result;
}

static PyObject *Model_joint_friction(ModelObject *self, PyObject *const *args,
                                      Py_ssize_t nargs, PyObject *kwnames)
{
    return fr_common(self, args, nargs, kwnames, FR_TAU);
}
static PyObject *Model_joint_normal_load(ModelObject *self, PyObject *const *args,
                                         Py_ssize_t nargs, PyObject *kwnames)
{
    return fr_common(self, args, nargs, kwnames, FR_LOAD);
}
static PyObject *Model_forward_dynamics_friction(ModelObject *self, PyObject *const *args,
                                                 Py_ssize_t nargs, PyObject *kwnames)
{
    return fr_common(self, args, nargs, kwnames, FR_FD);
}

/* actuator_outputs(actuators, tau, qd=None) -> structured (nv,) or (N, nv) */
static PyObject *Model_actuator_outputs(ModelObject *self, PyObject *const *args,
                                        Py_ssize_t nargs, PyObject *kwnames)
{
    static const char *const names[] = {"actuators", "tau", "qd"};
    PyObject *a[3];
    if (parse_args("actuator_outputs", args, nargs, kwnames, names, 3, 2, a) ||
        !model_data(self))
        return NULL;
    PyArrayObject *act = get_structs(a[0], actuator_descr, self->nv, "actuators",
                                     "actuator_dtype");
    if (!act)
        return NULL;
    vin tau, qd;
    PyObject *result = NULL;
    if (vin_get(a[1], self->nv, "tau", "nv", 1, &tau)) {
        Py_DECREF(act);
        return NULL;
    }
    if (vin_get(a[2], self->nv, "qd", "nv", 0, &qd)) {
        vin_release(&tau);
        Py_DECREF(act);
        return NULL;
    }
    vin *all[2] = {&tau, &qd};
    npy_intp N;
    int batched;
    PyArrayObject *out = NULL;
    if (batch_size(all, 2, &N, &batched))
        goto done;
    npy_intp dims[2] = {N, self->nv};
    Py_INCREF(actuator_output_descr);
    out = (PyArrayObject *)PyArray_Zeros(batched ? 2 : 1, batched ? dims : dims + 1,
                                         actuator_output_descr, 0);
    if (!out)
        goto done;
    mbd_actuator_output *o = PyArray_DATA(out);
    outcome oc;
    outcome_init(&oc);
    for (npy_intp k = 0; k < N; k++)
        if (outcome_add(&oc, mbd_actuator_outputs(self->m, PyArray_DATA(act), vin_row(&tau, k),
                                                  vin_row(&qd, k), o + k * self->nv),
                        k))
            break;
    if (outcome_finish(&oc, batched))
        goto done;
    result = (PyObject *)out;
    out = NULL;
done:
    Py_XDECREF(out);
    vin_release(&tau);
    vin_release(&qd);
    Py_DECREF(act);
    return result;
}

static PyObject *mod_actuator_reflected_inertia(PyObject *mod, PyObject *arg)
{
    (void)mod;
    if (!PyArray_Check(arg) ||
        !PyArray_EquivTypes(PyArray_DESCR((PyArrayObject *)arg), actuator_descr) ||
        PyArray_NDIM((PyArrayObject *)arg) != 1) {
        PyErr_SetString(PyExc_TypeError, "actuators must be a 1-D array of mbd.actuator_dtype");
        return NULL;
    }
    npy_intp n = PyArray_DIM((PyArrayObject *)arg, 0);
    PyArrayObject *act = get_structs(arg, actuator_descr, n, "actuators", "actuator_dtype");
    if (!act)
        return NULL;
    PyArrayObject *r = (PyArrayObject *)PyArray_SimpleNew(1, &n, NPY_DOUBLE);
    if (r) {
        const mbd_actuator *A = PyArray_DATA(act);
        for (npy_intp i = 0; i < n; i++)
            ((double *)PyArray_DATA(r))[i] = mbd_actuator_reflected_inertia(A + i);
    }
    Py_DECREF(act);
    return (PyObject *)r;
}

#define TOOLKIT_GETSETS                                                                       \
    {"frame_names", (getter)Model_get_frame_names, NULL,                                      \
     "The frames' names, in id order (Model.add_frame, URDF links merged into their "         \
     "parents).", NULL},

#define TOOLKIT_METHODS                                                                       \
    {"_add_frame", (PyCFunction)Model_add_frame, METH_VARARGS, NULL},                         \
        {"find_frame", (PyCFunction)Model_find_frame, METH_O,                                 \
         "find_frame(name) -> int\n\nThe id of the frame called name, or -1."},               \
        {"frame_placement", (PyCFunction)Model_frame_placement, METH_O,                       \
         "frame_placement(frame) -> (body, R, p)\n\nThe body a frame is fixed on (WORLD for " \
         "a world frame), its axes R (3, 3) and\norigin p (3,) in the body's coordinates. "   \
         "frame: id or name."},                                                               \
        {"frame_pose", (PyCFunction)(void (*)(void))Model_frame_pose, FAST,                   \
         "frame_pose(frame, q) -> (R, p)\n\nThe frame's world pose: axes R (3, 3) and origin " \
         "p (3,), or (N, 3, 3) and (N, 3)."},                                                 \
        {"frame_jacobian", (PyCFunction)(void (*)(void))Model_frame_jacobian, FAST,           \
         "frame_jacobian(frame, q, axes='world') -> J\n\n"                                    \
         "The frame's Jacobian (6, nv) or (N, 6, nv), rows (wx, wy, wz, vx, vy, vz), in the\n" \
         "convention axes: 'world' [omega; v of the body point at the world origin],\n"       \
         "'local' [omega; pdot] in the frame's axes, 'local_world_aligned' [omega; pdot]\n"   \
         "in world axes (MBD_REF_WORLD, MBD_REF_LOCAL, MBD_REF_LOCAL_WORLD_ALIGNED). The\n"   \
         "columns are those of qd (Tait-Bryan rates for floating/spherical joints)."},        \
        {"point_jacobian", (PyCFunction)(void (*)(void))Model_point_jacobian, FAST,           \
         "point_jacobian(body, point, q, axes='world') -> J\n\n"                              \
         "The same for a point of a body (body coordinates) with the body's axes."},          \
        {"frame_jacobian_dot_qd", (PyCFunction)(void (*)(void))Model_frame_jacobian_dot_qd,   \
         FAST,                                                                                \
         "frame_jacobian_dot_qd(frame, q, qd, axes='world') -> (jdot_qd, velocity)\n\n"       \
         "Jdot qd (6,) and J qd (6,) in a convention: J qdd + Jdot qd is the frame's\n"       \
         "spatial acceleration in it."},                                                      \
        {"point_jacobian_dot_qd", (PyCFunction)(void (*)(void))Model_point_jacobian_dot_qd,   \
         FAST,                                                                                \
         "point_jacobian_dot_qd(body, point, q, qd, axes='world') -> (jdot_qd, velocity)\n\n" \
         "The same for a point of a body with the body's axes."},                             \
        {"frame_classical_bias", (PyCFunction)(void (*)(void))Model_frame_classical_bias,     \
         FAST,                                                                                \
         "frame_classical_bias(frame, q, qd, axes='world') -> bias\n\n"                       \
         "[omegadot; pddot] of the frame's origin at qdd = 0, axes 'world' or 'body' (the\n"  \
         "frame's own): the classical acceleration is J qdd + bias with J of\n"               \
         "'local_world_aligned' or 'local'."},                                                \
        {"frame_velocity", (PyCFunction)(void (*)(void))Model_frame_velocity, FAST,           \
         "frame_velocity(frame, q, qd=None, axes='world') -> v\n\nJ qd (6,) in a convention " \
         "(kinematics, then mbd_frame_velocity)."},                                           \
        {"frame_acceleration", (PyCFunction)(void (*)(void))Model_frame_acceleration, FAST,   \
         "frame_acceleration(frame, q, qd=None, qdd=None, axes='world') -> a\n\n"             \
         "J qdd + Jdot qd (6,) in a convention."},                                            \
        {"frame_classical_acceleration",                                                      \
         (PyCFunction)(void (*)(void))Model_frame_classical_acceleration, FAST,               \
         "frame_classical_acceleration(frame, q, qd=None, qdd=None, axes='world') -> a\n\n"   \
         "[omegadot; pddot] of the frame's origin, axes 'world' or 'body'."},                 \
        {"center_of_mass_jacobian", (PyCFunction)(void (*)(void))Model_center_of_mass_jacobian, \
         FAST,                                                                                \
         "center_of_mass_jacobian(q) -> (com, Jc)\n\nThe centre of mass (3,) and its "        \
         "Jacobian (3, nv), cdot = Jc qd."},                                                  \
        {"friction_params", (PyCFunction)(void (*)(void))Model_friction_params, FAST,         \
         "friction_params(smoothing_velocity=0.0) -> params\n\n"                              \
         "One friction_dtype record per body from the model: viscous = damping, coulomb =\n"  \
         "friction, the load-dependent fields zero."},                                        \
        {"joint_friction", (PyCFunction)(void (*)(void))Model_joint_friction, FAST,           \
         "joint_friction(qd, params, q=None, qdd=None, loads=None) -> tau_friction\n\n"       \
         "tau_friction = b qd + (f_c + mu N_eff) tanh(qd / v_s), (nv,) or (N, nv). With q,\n" \
         "inverse dynamics at (q, qd, qdd, loads) first gives the joint wrenches the\n"       \
         "load-dependent terms read (q is needed when a load_coefficient is nonzero)."},      \
        {"joint_normal_load", (PyCFunction)(void (*)(void))Model_joint_normal_load, FAST,     \
         "joint_normal_load(body, params, q, qd=None, qdd=None, loads=None) -> N\n\n"         \
         "The normal load of body's joint after inverse dynamics at the state (moment arm\n"  \
         "from params[body]); a float or (N,)."},                                             \
        {"forward_dynamics_friction",                                                         \
         (PyCFunction)(void (*)(void))Model_forward_dynamics_friction, FAST,                  \
         "forward_dynamics_friction(q, qd, params, tau=None, loads=None) -> qdd\n\n"          \
         "qdd = M^-1 (tau - tau_friction(qd) + sum J^T loads - h); load_coefficient must\n"   \
         "be zero."},                                                                         \
        {"actuator_outputs", (PyCFunction)(void (*)(void))Model_actuator_outputs, FAST,       \
         "actuator_outputs(actuators, tau, qd=None) -> out\n\n"                               \
         "Per DOF (actuators: nv records of actuator_dtype) the motor torque, current,\n"     \
         "voltage, power and copper loss at tau and qd: an actuator_output_dtype array\n"     \
         "(nv,) or (N, nv)."},

#define TOOLKIT_FUNCTIONS                                                                     \
    {"actuator_reflected_inertia", (PyCFunction)mod_actuator_reflected_inertia, METH_O,       \
     "actuator_reflected_inertia(actuators) -> inertia\n\ncount n^2 J_rotor of each record " \
     "(0 without actuator): the armature to give the DOF."},
