"""mbd: Python interface to libmbd, a recursive multibody dynamics engine.

Build a model from Body objects (the fields and defaults of mbd_body_def) or load a URDF,
then call the algorithms with numpy arrays. Every state argument is one state, shape (n,),
or a batch, shape (N, n); a batch runs in C in one call and returns arrays with a leading
N axis. out= takes a preallocated result. Contiguous float64 input is used without a copy.

    import mbd
    m = mbd.Model()
    m.add_body(name="link", joint="revolute", axis=(0, 0, 1), mass=1.0, com=(0.5, 0, 0),
               inertia=(0.01, 0.1, 0.1))
    m.finalize()
    tau = m.inverse_dynamics(q, qd, qdd)            # (nv,) or (N, nv)

Library errors raise mbd.Error (status, name, message); library warnings are issued as
mbd.MbdWarning. Conventions (docs/conventions.md): SI units, z up, spatial vectors
[angular; linear], wrenches [torque; force], rotation matrices body axes in world
coordinates, Tait-Bryan angles x-y'-z''.
"""
import enum as _enum
import warnings as _warnings

import numpy as _np

from . import _core

__all__ = [
    "Body", "Constraints", "Error", "Joint", "Load", "MbdWarning", "Model", "Simulation",
    "StopSimulation", "WORLD", "load_dtype", "load_urdf", "load_urdf_string", "loads",
    "rotation_from_tait_bryan", "rotation_from_rpy", "tait_bryan_from_rotation",
    "rotation_from_quaternion", "quaternion_from_rotation", "tait_bryan_rate_matrix",
    "tait_bryan_rates", "floating_to_free", "free_to_floating", "status_name",
    "LOOP_RX", "LOOP_RY", "LOOP_RZ", "LOOP_TX", "LOOP_TY", "LOOP_TZ", "LOOP_POINT",
    "LOOP_WELD", "base_parameters", "identify", "pseudo_inertia_min_eigenvalue",
    "friction_dtype", "actuator_dtype", "actuator_output_dtype", "actuator_reflected_inertia",
]

__version__ = "0.1.0"

WORLD = _core.WORLD
MbdWarning = _core.MbdWarning
StopSimulation = _core.StopSimulation
load_dtype = _core.load_dtype

rotation_from_tait_bryan = _core.rotation_from_tait_bryan
rotation_from_rpy = _core.rotation_from_rpy
tait_bryan_from_rotation = _core.tait_bryan_from_rotation
rotation_from_quaternion = _core.rotation_from_quaternion
quaternion_from_rotation = _core.quaternion_from_rotation
tait_bryan_rate_matrix = _core.tait_bryan_rate_matrix
tait_bryan_rates = _core.tait_bryan_rates
floating_to_free = _core.floating_to_free
free_to_floating = _core.free_to_floating
status_name = _core.status_name
base_parameters = _core.base_parameters
identify = _core.identify
pseudo_inertia_min_eigenvalue = _core.pseudo_inertia_min_eigenvalue
friction_dtype = _core.friction_dtype
actuator_dtype = _core.actuator_dtype
actuator_output_dtype = _core.actuator_output_dtype
actuator_reflected_inertia = _core.actuator_reflected_inertia


class Error(Exception):
    """A libmbd call failed.

    Attributes: status (the negative status code, e.g. -3), name (its constant name,
    e.g. 'MBD_ERR_INERTIA', from mbd_status_name) and message (mbd_last_message(), which
    names the thing at fault, and the line for files). str(error) is 'NAME: message'.
    """

    def __init__(self, status, name, message):
        super().__init__(status, name, message)
        self.status = status
        self.name = name
        self.message = message

    def __str__(self):
        return "%s: %s" % (self.name, self.message)


_core._set_error_class(Error)


class Joint(_enum.IntEnum):
    """Joint types (mbd_joint_type); Body(joint=...) takes these or their lower-case names."""
    FIXED = 0
    REVOLUTE = 1
    PRISMATIC = 2
    HELICAL = 3
    SPHERICAL = 4
    FLOATING = 5
    FREE = 6


LOOP_RX, LOOP_RY, LOOP_RZ = 1, 2, 4
LOOP_TX, LOOP_TY, LOOP_TZ = 8, 16, 32
LOOP_POINT = 8 | 16 | 32
LOOP_WELD = 63

_DEFAULT = _core._body_default()
_FIELDS = ("name", "joint_name", "parent", "joint", "axis", "pitch", "pos", "tait_bryan",
           "mass", "com", "inertia", "has_limits", "lower", "upper", "effort", "velocity",
           "damping", "friction")


def _joint(value):
    if isinstance(value, str):
        try:
            return Joint[value.upper()]
        except KeyError:
            raise ValueError("unknown joint type %r (one of %s)"
                             % (value, ", ".join(j.name.lower() for j in Joint))) from None
    return Joint(value)


def _inertia(value):
    a = _np.asarray(value, dtype=float)
    if a.shape == (3,):
        return _np.diag(a)
    if a.shape == (9,):
        return a.reshape(3, 3)
    if a.shape != (3, 3):
        raise ValueError("inertia must be (3, 3), 9 values row by row, or 3 principal "
                         "moments; got shape %s" % (a.shape,))
    return a


class Body:
    """One body and the joint that attaches it to its parent (mbd_body_def).

    Keyword arguments and defaults are those of mbd_body_default(): a fixed, massless body
    at the parent's origin, axis z, parent WORLD.

    name        body name; None gives "body<id>"
    joint_name  joint name used in DOF names; None: the body's name
    parent      WORLD (-1), the id of a body added before, or its name
    joint       Joint or 'fixed', 'revolute', 'prismatic', 'helical', 'spherical',
                'floating', 'free'
    axis        revolute/prismatic/helical axis in the joint frame (normalised)
    pitch       helical: metres of travel per radian
    pos         joint frame origin in parent body coordinates
    tait_bryan  joint frame orientation in the parent (theta, psi, phi)
    mass        kg, >= 0
    com         centre of mass in body coordinates
    inertia     about the centre of mass, body axes: (3, 3), 9 values, or 3 principal moments
    has_limits, lower, upper, effort, velocity, damping, friction
                joint data kept for users (URDF <limit>, <dynamics>); not used by the
                algorithms

    Bodies read back from a model (Model.body, Model.bodies) also carry id, dof_address,
    dof_count and q_address.
    """

    __slots__ = _FIELDS + ("id", "dof_address", "dof_count", "q_address")

    def __init__(self, **kwargs):
        for field, default in zip(_FIELDS, _DEFAULT):
            setattr(self, field, kwargs.pop(field, default))
        if kwargs:
            raise TypeError("Body() got unexpected keyword arguments: %s"
                            % ", ".join(sorted(kwargs)))
        self.joint = _joint(self.joint)
        self.inertia = _inertia(self.inertia)
        self.id = self.dof_address = self.dof_count = self.q_address = None

    def _as_args(self, model):
        parent = self.parent
        if isinstance(parent, str):
            pid = model.find_body(parent)
            if pid < 0:
                raise KeyError("parent: no body named %r" % parent)
            parent = pid
        return (self.name, self.joint_name, parent, int(_joint(self.joint)), self.axis,
                self.pitch, self.pos, self.tait_bryan, self.mass, self.com,
                _inertia(self.inertia), bool(self.has_limits), self.lower, self.upper,
                self.effort, self.velocity, self.damping, self.friction)

    def __repr__(self):
        parts = []
        for field, default in zip(_FIELDS, _DEFAULT):
            value = getattr(self, field)
            if field == "inertia":
                if not _np.array_equal(_inertia(value), _inertia(default)):
                    parts.append("inertia=%r" % (_np.asarray(value).tolist(),))
            elif field == "joint":
                if int(value) != default:
                    parts.append("joint=%r" % _joint(value).name.lower())
            elif not _np.array_equal(_np.asarray(value, dtype=object),
                                     _np.asarray(default, dtype=object)):
                parts.append("%s=%r" % (field, value))
        if self.id is not None:
            parts.append("id=%d" % self.id)
        return "Body(%s)" % ", ".join(parts)


class Load:
    """An external force through a point of a body plus a pure torque (mbd_load).

    body         id or name of the body the load acts on
    force        force (3,), in vector_axes
    torque       pure torque (3,), in vector_axes
    point        body-fixed point the force goes through: body coordinates (point_axes
                 'body', the default) or world coordinates at the current pose ('world')
    vector_axes  'world' (default) or 'body'
    """

    __slots__ = ("body", "force", "torque", "point", "point_axes", "vector_axes")

    def __init__(self, body, force=(0.0, 0.0, 0.0), torque=(0.0, 0.0, 0.0),
                 point=(0.0, 0.0, 0.0), point_axes="body", vector_axes="world"):
        self.body = body
        self.force = force
        self.torque = torque
        self.point = point
        self.point_axes = point_axes
        self.vector_axes = vector_axes

    def __repr__(self):
        return ("Load(body=%r, force=%r, torque=%r, point=%r, point_axes=%r, vector_axes=%r)"
                % (self.body, self.force, self.torque, self.point, self.point_axes,
                   self.vector_axes))


def _axes(value, what):
    if value in ("world", 0):
        return 0
    if value in ("body", 1):
        return 1
    raise ValueError("%s must be 'world' or 'body', got %r" % (what, value))


def loads(items, model=None):
    """loads(items, model=None) -> array of load_dtype

    The loads of a sequence of Load as an array (bodies given by name need the model).
    The algorithms convert a list themselves; an array made once saves that per call.
    """
    try:
        items = list(items)
    except TypeError:
        raise TypeError("loads must be a sequence of mbd.Load or a load_dtype array, not %s"
                        % type(items).__name__) from None
    out = _np.zeros(len(items), dtype=load_dtype)
    for i, load in enumerate(items):
        if not isinstance(load, Load):
            raise TypeError("loads: item %d is %s, not an mbd.Load" % (i, type(load).__name__))
        body = load.body
        if isinstance(body, str):
            if model is None:
                raise TypeError("loads: a body given by name needs the model")
            bid = model.find_body(body)
            if bid < 0:
                raise KeyError("loads: no body named %r" % body)
            body = bid
        out[i]["body"] = body
        out[i]["point_axes"] = _axes(load.point_axes, "point_axes")
        out[i]["vector_axes"] = _axes(load.vector_axes, "vector_axes")
        out[i]["point"] = load.point
        out[i]["force"] = load.force
        out[i]["torque"] = load.torque
    return out


_core._set_load_converter(loads)


def _warn_model(model):
    for line in model._warning_text.splitlines():
        if line:
            _warnings.warn(line, MbdWarning, stacklevel=3)


class Model(_core.Model):
    """A multibody model and its workspace.

    Model(bodies=None, gravity=None, strict=False): an empty model; with bodies (a
    sequence of Body) they are added in order and the model is finalised. gravity in world
    axes (default (0, 0, -9.81)); strict turns inertia warnings into errors. Otherwise
    add_body(...) the bodies and finalize(). Model.from_urdf(path, ...) loads a URDF.

    After finalising the model is read-only and the algorithms run; each takes one state
    (q (nq,), qd and qdd (nv,)) or a batch ((N, nq), (N, nv)); an argument of shape (n,)
    is shared by every state of a batch. A model holds one workspace, used by one call at
    a time: calls on one model from several threads take turns, and a batch of 16 states
    or more runs without the GIL, so that other threads (other models) go on meanwhile.
    """

    __slots__ = ()

    def __init__(self, bodies=None, gravity=None, strict=False):
        if strict:
            self._set_strict(True)
        if gravity is not None:
            self._set_gravity(gravity)
        if bodies is not None:
            for b in bodies:
                self.add_body(b)
            self.finalize()

    def add_body(self, body=None, **kwargs):
        """add_body(body=None, **fields) -> id

        Adds a Body (or one built from the keyword arguments, see Body) and returns its
        id (0, 1, 2, ... in order of addition). A warning from the library (e.g. an
        inertia that violates the triangle inequality) is issued as MbdWarning.
        """
        if body is None:
            body = Body(**kwargs)
        elif kwargs:
            raise TypeError("add_body() takes a Body or keyword arguments, not both")
        elif not isinstance(body, Body):
            raise TypeError("add_body() takes an mbd.Body, got %s" % type(body).__name__)
        return self._add_body(*body._as_args(self))

    def add_frame(self, body, pos=None, tait_bryan=None, name=None):
        """add_frame(body, pos=None, tait_bryan=None, name=None) -> id

        Adds a frame fixed on body (id, name or WORLD) before finalize(): its origin pos
        and its axes turned by tait_bryan, in the body's coordinates (None: zero). name
        None gives "frame<id>"; names are unique. Frames are numbered 0, 1, ... in order
        of addition; the frame methods take an id or a name.
        """
        return self._add_frame(body, pos, tait_bryan, name)

    def with_parameters(self, pi):
        """with_parameters(pi) -> Model

        A new finalised model, this one with the inertial parameters pi (10 nbody,), the
        order of parameters() (mbd_model_with_parameters). A negative mass or an
        indefinite inertia raises Error (MBD_ERR_INERTIA, naming the body); a triangle
        inequality violation issues MbdWarning.
        """
        m = type(self).__new__(type(self))
        if self._with_parameters(m, pi) > 0:
            _warn_model(m)
        return m

    @classmethod
    def from_urdf(cls, path, floating_base=False, merge_fixed=True, strict=False):
        """from_urdf(path, floating_base=False, merge_fixed=True, strict=False) -> Model

        A classmethod: loads a URDF file into a finalised model (mbd_urdf_load_file). floating_base
        attaches the root link by a floating joint named "base" (DOFs base.x .. base.phi);
        merge_fixed merges the children of fixed joints into their parents; strict
        rejects inertia warnings. Load warnings are issued as MbdWarning; errors raise
        Error with the element and its line ("SOURCE:LINE: ...").
        """
        m = cls.__new__(cls)
        if m._load_urdf(path, False, floating_base, merge_fixed, strict) > 0:
            _warn_model(m)
        return m

    @classmethod
    def from_urdf_string(cls, xml, floating_base=False, merge_fixed=True, strict=False):
        """from_urdf_string(xml, floating_base=False, merge_fixed=True, strict=False) -> Model

        A classmethod: the same as from_urdf from a str or bytes (messages name the
        source "<string>").
        """
        m = cls.__new__(cls)
        if m._load_urdf(xml, True, floating_base, merge_fixed, strict) > 0:
            _warn_model(m)
        return m

    @property
    def warnings(self):
        """The warnings collected while building, one string each."""
        return [line for line in self._warning_text.splitlines() if line]

    def body(self, body):
        """body(id_or_name) -> Body

        The body's definition as stored (names, joint, placement, inertia, limits), with
        id, dof_address, dof_count and q_address.
        """
        t = self._body_def(body)
        b = Body.__new__(Body)
        for field, value in zip(_FIELDS, t[:18]):
            setattr(b, field, value)
        b.joint = Joint(b.joint)
        b.has_limits = bool(b.has_limits)
        b.id = body if isinstance(body, int) else self.find_body(body)
        b.dof_address, b.dof_count, b.q_address = t[18:21]
        return b

    @property
    def bodies(self):
        """All bodies (see body()), in id order."""
        return [self.body(i) for i in range(self.nbody)]

    @property
    def body_names(self):
        """The body names, in id order."""
        return tuple(self._body_def(i)[0] for i in range(self.nbody))

    def __len__(self):
        return self.nbody

    def __repr__(self):
        state = "finalised" if self.finalized else "building"
        return "<mbd.Model %s: %d bodies, nq=%d, nv=%d>" % (state, self.nbody, self.nq,
                                                             self.nv)


def load_urdf(path, floating_base=False, merge_fixed=True, strict=False):
    """load_urdf(path, floating_base=False, merge_fixed=True, strict=False) -> Model

    The same as Model.from_urdf.
    """
    return Model.from_urdf(path, floating_base, merge_fixed, strict)


def load_urdf_string(xml, floating_base=False, merge_fixed=True, strict=False):
    """load_urdf_string(xml, floating_base=False, merge_fixed=True, strict=False) -> Model

    The same as Model.from_urdf_string.
    """
    return Model.from_urdf_string(xml, floating_base, merge_fixed, strict)


_LOOP_ROW_NAMES = {"rx": LOOP_RX, "ry": LOOP_RY, "rz": LOOP_RZ, "tx": LOOP_TX,
                   "ty": LOOP_TY, "tz": LOOP_TZ, "point": LOOP_POINT, "weld": LOOP_WELD}


class Constraints(_core.Constraints):
    """Constraints(model): Lagrange-multiplier constraints on a finalised model
    (mbd_constraints.h, the paper's eqs 8-16), solved in the model's workspace.

    Rows are numbered in the order they are added; each add_* returns its first row.
    solve(t, q, qd, tau, loads) returns qdd and the multipliers lam: lam is ADDED to tau
    (W lam is the generalised force the constraints apply).
    """

    __slots__ = ()

    def add_loop(self, body_a, body_b=WORLD, pos_a=(0.0, 0.0, 0.0),
                 tait_bryan_a=(0.0, 0.0, 0.0), pos_b=(0.0, 0.0, 0.0),
                 tait_bryan_b=(0.0, 0.0, 0.0), rows="point"):
        """add_loop(body_a, body_b=WORLD, pos_a, tait_bryan_a, pos_b, tait_bryan_b,
                    rows='point') -> first row

        A loop closure between frame A on body_a and frame B on body_b (WORLD: a frame
        fixed in the world); bodies by id or name. rows: 'point' (3 rows), 'weld' (6),
        an int of LOOP_* bits, or a sequence of 'rx', 'ry', 'rz', 'tx', 'ty', 'tz'.
        lam is the wrench [torque; force] that body_b applies to body_a along A's axes.
        """
        model = self.model

        def body_id(b, what):
            if isinstance(b, str):
                i = model.find_body(b)
                if i < 0:
                    raise KeyError("%s: no body named %r" % (what, b))
                return i
            return int(b)

        if isinstance(rows, str):
            bits = _LOOP_ROW_NAMES.get(rows.lower())
            if bits is None:
                raise ValueError("rows: unknown name %r" % rows)
        elif isinstance(rows, int):
            bits = rows
        else:
            bits = 0
            for r in rows:
                if r not in _LOOP_ROW_NAMES:
                    raise ValueError("rows: unknown name %r" % (r,))
                bits |= _LOOP_ROW_NAMES[r]
        if bits < 0:
            raise ValueError("rows must be a nonzero set of LOOP_* bits")
        return self._add_loop(body_id(body_a, "body_a"), pos_a, tait_bryan_a,
                              body_id(body_b, "body_b"), pos_b, tait_bryan_b, bits)


Simulation = _core.Simulation
