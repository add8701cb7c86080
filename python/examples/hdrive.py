#!/usr/bin/env python3
"""The H-drive of the paper (appendix B) built from Python, and the disturbance wrench its
motion puts on the platform (Figs 19-21), as the C demo (examples/hdrive, make demo)
computes it.

The model mirrors examples/hdrive/hdrive_model.c with the parameters of hdrive_params.c
(every body assembled from its parts the same way); the movement profile is the demo's
default (quintic rest-to-rest moves, examples/hdrive/hdrive_profile.c). Inverse dynamics
with the platform held runs over the whole profile in one batched call; the wrench is what
the bearings apply to the platform, world axes, about its geometric centre.

    PYTHONPATH=build/python python3 python/examples/hdrive.py [--out DIR] [--csv]
        [--samples N]

Writes DIR/hdrive_wrench.png with matplotlib when it is installed, else (or with --csv)
DIR/hdrive_wrench.csv. Default DIR: build/hdrive_py.
"""
import argparse
import math
import os
import sys
import tempfile
import time

import numpy as np

import mbd


# ---- parameters (examples/hdrive/hdrive_params.c: sources and assumptions are there) -----

class Assembly:
    """Mass, first moment and second moment about the assembly origin of parts."""

    def __init__(self):
        self.mass = 0.0
        self.moment = [0.0, 0.0, 0.0]
        self.inertia = [0.0] * 9

    def add(self, m, c, Jc):
        r2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2]
        self.mass += m
        for i in range(3):
            self.moment[i] += m * c[i]
            for j in range(3):
                self.inertia[3 * i + j] += Jc[3 * i + j] + m * ((r2 if i == j else 0.0)
                                                                - c[i] * c[j])

    def result(self):
        """mass, centre of mass, inertia about the centre of mass (parallel-axis theorem)"""
        c = [self.moment[i] / self.mass for i in range(3)]
        r2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2]
        J = [self.inertia[3 * i + j] - self.mass * ((r2 if i == j else 0.0) - c[i] * c[j])
             for i in range(3) for j in range(3)]
        return self.mass, c, J


def box(m, lx, ly, lz):
    return [m / 12.0 * (ly * ly + lz * lz), 0.0, 0.0,
            0.0, m / 12.0 * (lx * lx + lz * lz), 0.0,
            0.0, 0.0, m / 12.0 * (lx * lx + ly * ly)]


def cylinder(m, r, h):
    a = m / 12.0 * (3.0 * r * r + h * h)
    return [a, 0.0, 0.0, 0.0, a, 0.0, 0.0, 0.0, 0.5 * m * r * r]


def rod(m, e):
    L2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2]
    return [m / 12.0 * ((L2 if i == j else 0.0) - e[i] * e[j])
            for i in range(3) for j in range(3)]


ZERO9 = [0.0] * 9


def hdrive_params():
    p = {}
    # platform: base plate, two magnet tracks, four guide carriages, a cable clamp
    a = Assembly()
    plate_m = 0.300 * 0.300 * 0.010 * 2700.0
    a.add(plate_m, [0.0, 0.0, 0.0], box(plate_m, 0.300, 0.300, 0.010))
    for side in (-1, 1):
        a.add(0.45, [side * 0.120, 0.0, 0.020], box(0.45, 0.020, 0.280, 0.030))
    for sx in (-1, 1):
        for sy in (-1, 1):
            a.add(0.06, [sx * 0.135, sy * 0.130, 0.012], ZERO9)
    a.add(0.12, [0.100, -0.080, 0.020], ZERO9)
    p["m1"], p["r1lcl"], p["J1"] = a.result()
    # beam: aluminium bar, two coil units, the rotary motor's stator
    a = Assembly()
    beam_m = 0.280 * 0.040 * 0.020 * 2700.0
    a.add(beam_m, [0.0, 0.0, 0.0], box(beam_m, 0.280, 0.040, 0.020))
    for side in (-1, 1):
        a.add(0.12, [side * 0.120, 0.0, -0.015], box(0.12, 0.020, 0.060, 0.030))
    a.add(0.18, [0.0, 0.008, -0.020], cylinder(0.18, 0.020, 0.025))
    p["m2"], p["r2lcl"], p["J2"] = a.result()
    p["r21"] = [0.003, -0.005, 0.045]
    # rotor + arm: rotor disc, bent rod, tool at the tip
    a = Assembly()
    a.add(0.08, [0.0, 0.0, -0.005], cylinder(0.08, 0.015, 0.015))
    tip = [0.120, 0.015, -0.020]
    a.add(0.15, [0.5 * tip[0], 0.5 * tip[1], 0.5 * tip[2]], rod(0.15, tip))
    a.add(0.07, tip, ZERO9)
    p["m3"], p["r3lcl"], p["J3"] = a.result()
    p["r32"] = [0.002, 0.008, -0.030]
    p["gravity"] = 9.81
    p["lin_friction"] = 2.0
    p["rot_friction"] = 0.005
    return p


def hdrive_model(p):
    """examples/hdrive/hdrive_model.c: platform (floating), beam (prismatic along the
    platform's e2), arm (revolute about the beam's e3)."""
    m = mbd.Model(gravity=(0.0, 0.0, -p["gravity"]))
    platform = m.add_body(name="platform", joint_name="platform", joint="floating",
                          mass=p["m1"], com=p["r1lcl"], inertia=p["J1"])
    beam = m.add_body(name="beam", joint_name="y_LM", parent=platform, joint="prismatic",
                      axis=(0.0, 1.0, 0.0), pos=p["r21"], mass=p["m2"], com=p["r2lcl"],
                      inertia=p["J2"], friction=p["lin_friction"])
    m.add_body(name="arm", joint_name="phi_RM", parent=beam, joint="revolute",
               axis=(0.0, 0.0, 1.0), pos=p["r32"], mass=p["m3"], com=p["r3lcl"],
               inertia=p["J3"], friction=p["rot_friction"])
    m.finalize()
    return m


# ---- the demo's default profile (examples/hdrive/hdrive_profile.c) ----------------------

PROFILE = {
    "beam": {"start": -0.05, "stroke": 0.10, "time": 0.5, "delay": 0.0},
    "arm": {"start": -math.pi / 4.0, "stroke": math.pi / 2.0, "time": 0.5, "delay": 0.25},
    "dwell": 0.25,
    "reps": 2,
}


def half_cycle(prof):
    b, a = prof["beam"], prof["arm"]
    return max(b["delay"] + b["time"], a["delay"] + a["time"]) + prof["dwell"]


def duration(prof):
    return prof["dwell"] + 2.0 * prof["reps"] * half_cycle(prof)


def quintic_move(D, T, t):
    """rest-to-rest s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 over T: position, velocity,
    acceleration at the times t (array)"""
    iT = 1.0 / T
    u = t * iT
    u2 = u * u
    s0 = D * u2 * u * (10.0 + u * (-15.0 + 6.0 * u))
    s1 = D * iT * u2 * (30.0 + u * (-60.0 + 30.0 * u))
    s2 = D * iT * iT * u * (60.0 + u * (-180.0 + 120.0 * u))
    before, after = t <= 0.0, t >= T
    s0 = np.where(before, 0.0, np.where(after, D, s0))
    s1 = np.where(before | after, 0.0, s1)
    s2 = np.where(before | after, 0.0, s2)
    return s0, s1, s2


def axis_profile(prof, move, t):
    th = half_cycle(prof)
    tr = t - prof["dwell"]
    k = np.where(tr > 0.0, np.floor(tr / th), 0.0)
    k = np.minimum(k, 2.0 * prof["reps"] - 1.0)
    s0, s1, s2 = quintic_move(move["stroke"], move["time"], tr - k * th - move["delay"])
    forward = (k.astype(np.int64) & 1) == 0
    pos = np.where(forward, move["start"] + s0, move["start"] + move["stroke"] - s0)
    return pos, np.where(forward, s1, -s1), np.where(forward, s2, -s2)


def profile(prof, t):
    """q, qd, qdd (N, 8) in eq 23's order; the platform is held at zero"""
    q, qd, qdd = (np.zeros((len(t), 8)) for _ in range(3))
    for col, name in ((6, "beam"), (7, "arm")):
        q[:, col], qd[:, col], qdd[:, col] = axis_profile(prof, prof[name], t)
    return q, qd, qdd


# ---- output ---------------------------------------------------------------------------------

WRENCH = ("bearing.tx", "bearing.ty", "bearing.tz", "bearing.fx", "bearing.fy", "bearing.fz")


def write_csv(path, names, columns):
    """the whole file or nothing: written beside path, then renamed over it"""
    rows = np.column_stack(columns)
    fd, tmp = tempfile.mkstemp(prefix=".hdrive_", dir=os.path.dirname(path) or ".")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(",".join(names) + "\n")
            for row in rows:
                f.write(",".join("%.17g" % v for v in row) + "\n")
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def plot(path, t, w):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for ax, col, label, fig_no in ((axes[0], 4, "F_y [N]", 19), (axes[1], 0, "T_x [N m]", 20),
                                   (axes[2], 2, "T_z [N m]", 21)):
        ax.plot(t, w[:, col], lw=1.5)
        ax.set_ylabel(label)
        ax.set_title("Fig %d: bearings on the platform, world axes, about its centre" % fig_no,
                     fontsize=9)
        ax.grid(True)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    tmp = path + ".tmp.png"
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=os.path.join("build", "hdrive_py"),
                    help="output directory (default build/hdrive_py)")
    ap.add_argument("--csv", action="store_true", help="write the CSV even with matplotlib")
    ap.add_argument("--samples", type=int, default=0,
                    help="samples over the profile (default: 1 kHz)")
    args = ap.parse_args(argv)

    p = hdrive_params()
    m = hdrive_model(p)
    T = duration(PROFILE)
    n = args.samples if args.samples > 1 else int(round(T * 1000.0)) + 1
    k = np.arange(n, dtype=float)
    t = T * k / (n - 1)
    t[-1] = T
    q, qd, qdd = profile(PROFILE, t)

    start = time.perf_counter()
    tau = m.inverse_dynamics(q, qd, qdd)          # actuator loads (no friction)
    _, centre = m.body_pose("platform", q)        # the platform's geometric centre
    w = m.joint_wrench("platform", q, qd, qdd, axes="world", point=centre)
    elapsed = time.perf_counter() - start

    print("H-drive from Python: %d samples over %.4g s (%.4g Hz), masses %.4g, %.4g, %.4g kg"
          % (n, T, (n - 1) / T, p["m1"], p["m2"], p["m3"]))
    print("  inverse dynamics, poses and wrenches of all samples: %.3g ms (%.3g us per sample)"
          % (1e3 * elapsed, 1e6 * elapsed / n))
    for i, name in enumerate(("T_x", "T_y", "T_z", "F_x", "F_y", "F_z")):
        print("  %s  min %11.5g  max %11.5g  %s" % (name, w[:, i].min(), w[:, i].max(),
                                                   "N m" if i < 3 else "N"))
    os.makedirs(args.out, exist_ok=True)
    try:
        if args.csv:
            raise ImportError
        import matplotlib  # noqa: F401
    except ImportError:
        path = os.path.join(args.out, "hdrive_wrench.csv")
        write_csv(path, ("t", "q.y_LM", "q.phi_RM") + WRENCH + ("lambda.y_LM", "lambda.phi_RM"),
                  [t, q[:, 6], q[:, 7]] + [w[:, i] for i in range(6)] + [tau[:, 6], tau[:, 7]])
        print("wrote %s%s" % (path, "" if args.csv else " (matplotlib is not installed)"))
    else:
        path = os.path.join(args.out, "hdrive_wrench.png")
        plot(path, t, w)
        print("wrote %s" % path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
