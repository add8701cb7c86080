#!/usr/bin/env python3
"""Derives the H-drive's closed-form equations of motion and prints them as C.

The derivation follows the paper's appendix D (EQUATIONCOMPUTATION3D.m), with SymPy in
place of the MATLAB Symbolic Toolbox:
  - passive rotation matrices A (eqs 19-22), e^1 = A^10 e^0, for the platform (eq 27),
    the beam (eq 28, same as the platform) and the arm (eq 29, phi_p + phi_RM);
  - centres of mass as row vectors times A (eqs 24-26), world components;
  - angular velocities (eqs 30-32), world components;
  - T from eq 5 with each inertia tensor turned to world axes, A^T J A; the rotational
    term omega . (A^T J A omega) is evaluated as (A omega) . J (A omega), where the
    listing's simple() brings A omega (the body-axes angular velocity) to its short form;
  - V from eq 6 with g = (0, 0, -gravity);
  - Lagrange's equations (eq 10): lefthand = d/dt dT/dqd - dT/dq + dV/dq;
    M = coefficients of qdd in lefthand, H = the rest (qdd = 0), lambda = lefthand
    (eq 16 with W = I and tau = 0);
  - the base wrench (what the bearings apply) from the momentum balance of the three
    bodies, Newton and Euler on the same kinematics;
  - the derivatives of lambda and of the base wrench with respect to q and qd (qdd held),
    by forward differentiation of their cse'd expression graphs (graph_derivatives).
The time derivative is the chain rule over q and qd (the paper's tdiff.m). simple() here is
a cheap exact normal form modulo sin^2 + cos^2 = 1 used on the small expressions only;
no simplify() on the big ones: they go straight to common-subexpression elimination
(sympy.cse). The output is deterministic; generation takes about a minute.

usage: python3 examples/hdrive/gen_closed_form.py [OUTPUT.c]   (stdout without a path)
       make closed-form   runs it into examples/hdrive/hdrive_closed_form.c
"""

import sys

import sympy as sp
from sympy.printing.c import C99CodePrinter

NQ = 8
QNAMES = ["x_p", "y_p", "z_p", "theta_p", "psi_p", "phi_p", "y_LM", "phi_RM"]


def sym_vec(prefix, n):
    return [sp.Symbol("%s%d" % (prefix, i)) for i in range(n)]


# ---- symbols: coordinates and their rates ---------------------------------------------
q = [sp.Symbol(n) for n in QNAMES]
qd = [sp.Symbol(n + "_d") for n in QNAMES]
qdd = [sp.Symbol(n + "_dd") for n in QNAMES]
x_p, y_p, z_p, theta_p, psi_p, phi_p, y_LM, phi_RM = q


# ---- symbols: parameters, each mapped to its field of hdrive_params -------------------
PARAM_FIELDS = {}  # symbol -> C expression


def param(name, field):
    s = sp.Symbol(name)
    PARAM_FIELDS[s] = field
    return s


m1 = param("m1", "p->m1")
m2 = param("m2", "p->m2")
m3 = param("m3", "p->m3")
gravity = param("gravity", "p->gravity")


def inertia(k):
    # symmetric: the upper triangle of the row-major J<k>[9]
    names = {}
    for (i, j) in [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)]:
        names[(i, j)] = param("J%d_%d%d" % (k, i, j), "p->J%d[%d]" % (k, 3 * i + j))
    return sp.Matrix(3, 3, lambda i, j: names[(min(i, j), max(i, j))])


def offset(name):
    return sp.Matrix([[param("%s_%s" % (name, c), "p->%s[%d]" % (name, i))
                       for i, c in enumerate("xyz")]])


J1, J2, J3 = inertia(1), inertia(2), inertia(3)
r1lcl, r21, r2lcl, r32, r3lcl = (offset(n) for n in ("r1lcl", "r21", "r2lcl", "r32", "r3lcl"))


# ---- rotation matrices (eqs 19-22, 27-29) ------------------------------------------------
def A_x(a):
    return sp.Matrix([[1, 0, 0], [0, sp.cos(a), sp.sin(a)], [0, -sp.sin(a), sp.cos(a)]])


def A_y(a):
    return sp.Matrix([[sp.cos(a), 0, -sp.sin(a)], [0, 1, 0], [sp.sin(a), 0, sp.cos(a)]])


def A_z(a):
    return sp.Matrix([[sp.cos(a), sp.sin(a), 0], [-sp.sin(a), sp.cos(a), 0], [0, 0, 1]])


A1alpha_0 = A_x(theta_p)
A1beta_0 = A_y(psi_p) * A1alpha_0
A1_0 = A_z(phi_p) * A1beta_0
A2_0 = A1_0
A3_0 = A_z(phi_p + phi_RM) * A1beta_0   # eq 29: A^10 with phi_p replaced by phi_p + phi_RM

# ---- centres of mass, world components (eqs 24-26) ---------------------------------------
r_p = sp.Matrix([[x_p, y_p, z_p]])
slide = sp.Matrix([[0, y_LM, 0]])
r_CM1 = (r_p + r1lcl * A1_0).T
r_CM2 = (r_p + (r21 + slide) * A1_0 + r2lcl * A2_0).T
r_CM3 = (r_p + (r21 + slide) * A1_0 + r32 * A2_0 + r3lcl * A3_0).T


def tdiff(expr):
    """Time derivative along q(t): chain rule over q and qd (the paper's tdiff.m)."""
    def one(e):
        out = 0
        for qi, qdi, qddi in zip(q, qd, qdd):
            out += sp.diff(e, qi) * qdi + sp.diff(e, qdi) * qddi
        return out
    if isinstance(expr, sp.MatrixBase):
        return expr.applyfunc(one)
    return one(expr)


r_CM1d, r_CM2d, r_CM3d = tdiff(r_CM1), tdiff(r_CM2), tdiff(r_CM3)

# ---- angular velocities, world components (eqs 30-32) ------------------------------------
theta_pd, psi_pd, phi_pd, phi_RMd = qd[3], qd[4], qd[5], qd[7]
omega_10 = (sp.Matrix([[theta_pd, 0, 0]]) + sp.Matrix([[0, psi_pd, 0]]) * A1alpha_0
            + sp.Matrix([[0, 0, phi_pd]]) * A1beta_0).T
omega_20 = omega_10
omega_30 = (sp.Matrix([[theta_pd, 0, 0]]) + sp.Matrix([[0, psi_pd, 0]]) * A1alpha_0
            + sp.Matrix([[0, 0, phi_pd + phi_RMd]]) * A1beta_0).T

# ---- the paper's simple(): a normal form modulo sin^2 + cos^2 = 1 -------------------------
def simple(expr, angles):
    """Polynomial normal form of a trigonometric polynomial in the given angles: with
    s = sin(a), c = cos(a), every c^2 is rewritten as 1 - s^2 until c appears at most
    linearly. Cheap and exact; it stands in for MATLAB's simple() on the small expressions
    where the listing calls it (the angular velocities of eqs 30-32 in body components)."""
    S = {a: sp.Symbol("S_" + str(i)) for i, a in enumerate(angles)}
    C = {a: sp.Symbol("C_" + str(i)) for i, a in enumerate(angles)}
    e = expr.subs({sp.sin(a): S[a] for a in angles}).subs({sp.cos(a): C[a] for a in angles})
    e = sp.expand(e)
    if e == 0:
        return e
    gens = sorted(e.free_symbols, key=lambda s: s.name)
    pos = {s: k for k, s in enumerate(gens)}
    terms = dict(sp.Poly(e, *gens).terms())
    while True:
        out, changed = {}, False
        for mon, coef in terms.items():
            hit = next((a for a in angles if C[a] in pos and mon[pos[C[a]]] >= 2), None)
            if hit is None:
                out[mon] = out.get(mon, 0) + coef
                continue
            changed = True
            lowered = list(mon)
            lowered[pos[C[hit]]] -= 2
            out[tuple(lowered)] = out.get(tuple(lowered), 0) + coef   # c^2 -> 1 ...
            if S[hit] not in pos:
                gens.append(S[hit])
                pos[S[hit]] = len(gens) - 1
                out = {m + (0,): v for m, v in out.items()}
                terms = {m + (0,): v for m, v in terms.items()}
                lowered.append(0)
            lowered[pos[S[hit]]] += 2
            out[tuple(lowered)] = out.get(tuple(lowered), 0) - coef  # ... - s^2
        terms = {m: v for m, v in out.items() if v != 0}
        if not changed:
            break
    poly = sp.Add(*[c * sp.Mul(*[g ** k for g, k in zip(gens, m)]) for m, c in terms.items()])
    return poly.subs({S[a]: sp.sin(a) for a in angles}).subs({C[a]: sp.cos(a) for a in angles})


# ---- kinetic energy (eq 5), inertia turned to world axes: A^T J A ------------------------
# omega . (A^T J A omega) = (A omega) . J (A omega): A omega is the angular velocity in body
# components, which simple() brings to its short form. The arm's angles enter through
# gamma = phi_p + phi_RM only (eq 29).
gamma = sp.Symbol("gamma")
w1_body = (A1_0 * omega_10).applyfunc(lambda e: simple(e, [theta_p, psi_p, phi_p]))
w2_body = w1_body
w3_body = (A3_0 * omega_30).subs(phi_p + phi_RM, gamma).applyfunc(
    lambda e: simple(e, [theta_p, psi_p, gamma])).subs(gamma, phi_p + phi_RM)
half = sp.Rational(1, 2)
T = (half * m1 * (r_CM1d.T * r_CM1d)[0] + half * (w1_body.T * J1 * w1_body)[0]
     + half * m2 * (r_CM2d.T * r_CM2d)[0] + half * (w2_body.T * J2 * w2_body)[0]
     + half * m3 * (r_CM3d.T * r_CM3d)[0] + half * (w3_body.T * J3 * w3_body)[0])

# ---- potential energy (eq 6), g = (0, 0, -gravity) ----------------------------------------
g_vec = sp.Matrix([[0, 0, -gravity]])
V = -(m1 * (g_vec * r_CM1)[0] + m2 * (g_vec * r_CM2)[0] + m3 * (g_vec * r_CM3)[0])

# ---- Lagrange's equations (eq 10) --------------------------------------------------------
T_qd = [sp.diff(T, v) for v in qd]
lefthand = [tdiff(T_qd[i]) - sp.diff(T, q[i]) + sp.diff(V, q[i]) for i in range(NQ)]
zero_qdd = {v: 0 for v in qdd}
# M_ij: coefficient of qdd_j (lefthand is linear in qdd); H: the rest
M = [[sp.diff(lefthand[i], qdd[j]) for j in range(NQ)] for i in range(NQ)]
H = [lefthand[i].subs(zero_qdd) for i in range(NQ)]

# ---- the base wrench: the momentum balance of the three bodies ---------------------------
# What the world applies to the mechanism (the platform's bearings), world axes about the
# world origin, [torque; force]: the rate of change of the momentum minus gravity,
#   force  = sum m_i (a_i - g),   torque = sum r_i x m_i (a_i - g) + d/dt (A_i^T J_i w_i)
# with a_i the centre of mass's acceleration and A_i^T J_i w_i the body's angular momentum
# about its centre of mass in world components (w_i in body components, as in T). It comes
# from Newton and Euler, not from Lagrange's equations: its force is lambda[0:3] only if both
# derivations are right.
g_col = g_vec.T
base_force = sp.zeros(3, 1)
base_torque = sp.zeros(3, 1)
for m_i, r_i, rd_i, A_i, J_i, w_i in ((m1, r_CM1, r_CM1d, A1_0, J1, w1_body),
                                      (m2, r_CM2, r_CM2d, A2_0, J2, w2_body),
                                      (m3, r_CM3, r_CM3d, A3_0, J3, w3_body)):
    f_i = m_i * (tdiff(rd_i) - g_col)
    base_force += f_i
    base_torque += r_i.cross(f_i) + tdiff(A_i.T * (J_i * w_i))
base_wrench = list(base_torque) + list(base_force)


# ---- C output --------------------------------------------------------------------------
class Printer(C99CodePrinter):
    """C99 printer that writes small integer powers as products (no pow calls)."""

    def _print_Pow(self, expr):
        b, e = expr.base, expr.exp
        if e.is_Integer and 1 < abs(int(e)) <= 4:
            prod = "*".join(["(%s)" % self._print(b)] * abs(int(e)))
            return prod if e > 0 else "1.0/(%s)" % prod
        return super()._print_Pow(expr)

    def _print_Rational(self, expr):
        return "(%d.0/%d.0)" % (expr.p, expr.q)


printer = Printer()


def c_expr(e):
    return printer.doprint(e)


def locals_for(exprs, extra_inputs):
    """Declarations of the parameters and inputs the expressions use (no unused locals)."""
    used = set()
    for e in exprs:
        used |= e.free_symbols
    lines = []
    for s in sorted(PARAM_FIELDS, key=lambda s: s.name):
        if s in used:
            lines.append("    const double %s = %s;" % (s.name, PARAM_FIELDS[s]))
    for arr, syms in extra_inputs:
        for i, s in enumerate(syms):
            if s in used:
                lines.append("    const double %s = %s[%d];" % (s.name, arr, i))
    return lines


def common_subexpressions(exprs):
    return sp.cse(exprs, symbols=sp.numbered_symbols("t"), order="none",
                  optimizations="basic")


def function_text(signature, definitions, outputs, extra_inputs, doc):
    """definitions: (symbol, expression) in the order they are computed; outputs:
    (C lvalue, expression of the definitions and inputs)."""
    # keep only the definitions the outputs need (a value whose derivatives alone are used
    # is dead), then declare only the parameters and inputs the code uses (-Werror: no
    # unused locals)
    needed = set()
    for _, e in outputs:
        needed |= e.free_symbols
    kept = []
    for sym, e in reversed(definitions):
        if sym in needed:
            kept.append((sym, e))
            needed |= e.free_symbols
    definitions = kept[::-1]
    body = locals_for([e for _, e in definitions] + [e for _, e in outputs], extra_inputs)
    for sym, e in definitions:
        body.append("    const double %s = %s;" % (sym.name, c_expr(e)))
    for lhs, e in outputs:
        body.append("    %s = %s;" % (lhs, c_expr(e) if e != 0 else "0.0"))
    return "/* %s */\n%s\n{\n%s\n}\n" % (doc, signature, "\n".join(body))


def emit_function(signature, outputs, extra_inputs, doc, cse=None):
    """outputs: list of (C lvalue, sympy expression); cse over all of them together (or the
    given result of common_subexpressions on them)."""
    replacements, reduced = cse or common_subexpressions([e for _, e in outputs])
    return function_text(signature, replacements, [(lhs, e) for (lhs, _), e in
                                                   zip(outputs, reduced)], extra_inputs, doc)


def graph_derivatives(replacements, reduced, wrt):
    """Forward-mode differentiation of a cse'd expression graph. Each definition
    t = e(inputs, earlier t) gets dt/dv = sum over the symbols s of e of (de/ds) (ds/dv),
    one new definition per nonzero dt/dv (de/ds is shared by all v when s depends on more
    than one). This keeps the graph's sharing: differentiating the expanded expressions
    and eliminating common subexpressions again gives code of the same size at many times
    the cost. Returns the definitions (the graph's own, in order, with their derivatives
    after each) and, for each reduced expression, {v: derivative} of its nonzero ones."""
    deriv = {v: {v: sp.Integer(1)} for v in wrt}
    definitions = []

    def differentiate(e, tag):
        out = {}
        for s in sorted((s for s in e.free_symbols if deriv.get(s)), key=lambda s: s.name):
            de_ds = sp.diff(e, s)
            if len(deriv[s]) > 1 and not (de_ds.is_Symbol or de_ds.is_Number):
                shared = sp.Symbol("p%s_%s" % (tag, s.name))
                definitions.append((shared, de_ds))
                de_ds = shared
            for v, ds_dv in deriv[s].items():
                out[v] = out.get(v, sp.S.Zero) + de_ds * ds_dv
        return {v: out[v] for v in wrt if v in out and out[v] != 0}

    for sym, e in replacements:
        definitions.append((sym, e))
        deriv[sym] = {}
        for v, d in differentiate(e, sym.name).items():
            if not (d.is_Symbol or d.is_Number):
                named = sp.Symbol("d%s_%s" % (sym.name, v.name))
                definitions.append((named, d))
                d = named
            deriv[sym][v] = d
    return definitions, [differentiate(e, "o%d" % i) for i, e in enumerate(reduced)]


def emit_derivatives(signature, cse, wrt_arrays, n_out, extra_inputs, doc):
    """d out_i / d v for each (C array, variables) of wrt_arrays: array[len(vars) i + j] =
    d out_i / d vars[j], row-major; cse: the cse'd graph of the n_out outputs."""
    wrt = [v for _, vs in wrt_arrays for v in vs]
    definitions, grads = graph_derivatives(cse[0], cse[1], wrt)
    outputs = []
    for arr, vs in wrt_arrays:
        for i in range(n_out):
            for j, v in enumerate(vs):
                outputs.append(("%s[%d]" % (arr, len(vs) * i + j), grads[i].get(v, sp.S.Zero)))
    return function_text(signature, definitions, outputs, extra_inputs, doc)


def main():
    out_path = sys.argv[1] if len(sys.argv) > 1 else None
    inputs_q = [("q", q)]
    inputs_qqd = [("q", q), ("qd", qd)]
    inputs_all = [("q", q), ("qd", qd), ("qdd", qdd)]

    # M is symmetric: compute the upper triangle, mirror it
    m_out = [("M[%d]" % (8 * i + j), M[i][j]) for i in range(NQ) for j in range(i, NQ)]
    f_M = emit_function(
        "void hdrive_closed_form_M(const hdrive_params *p, const double q[8], double M[64])",
        m_out, inputs_q, "mass matrix M(q): coefficients of qdd in Lagrange's equations")
    mirror = "\n".join("    M[%d] = M[%d];" % (8 * j + i, 8 * i + j)
                       for i in range(NQ) for j in range(i + 1, NQ))
    f_M = f_M[:f_M.rstrip().rfind("}")] + "    /* lower triangle */\n" + mirror + "\n}\n"

    f_H = emit_function(
        "void hdrive_closed_form_H(const hdrive_params *p, const double q[8], "
        "const double qd[8],\n                          double H[8])",
        [("H[%d]" % i, H[i]) for i in range(NQ)], inputs_qqd,
        "H(q, qd): Lagrange's equations with qdd = 0 (centripetal, Coriolis, gravity)")

    cse_L = common_subexpressions(lefthand)
    f_L = emit_function(
        "void hdrive_closed_form_lambda(const hdrive_params *p, const double q[8], "
        "const double qd[8],\n                               const double qdd[8], "
        "double lambda[8])",
        [("lambda[%d]" % i, lefthand[i]) for i in range(NQ)], inputs_all,
        "lambda = M qdd + H (eq 16 with W = I, tau = 0): the generalised constraint forces",
        cse_L)
    f_dL = emit_derivatives(
        "void hdrive_closed_form_lambda_derivatives(const hdrive_params *p, const double q[8],"
        "\n                                           const double qd[8], const double qdd[8],"
        "\n                                           double dlambda_dq[64], "
        "double dlambda_dqd[64])",
        cse_L, [("dlambda_dq", q), ("dlambda_dqd", qd)], NQ, inputs_all,
        "d lambda_i / d q_j and d lambda_i / d qd_j at [8 i + j]: the derivatives of the\n"
        "   generalised forces lambda (with qdd held), by forward differentiation of its graph")

    cse_W = common_subexpressions(base_wrench)
    f_W = emit_function(
        "void hdrive_closed_form_base_wrench(const hdrive_params *p, const double q[8], "
        "const double qd[8],\n                                    const double qdd[8], "
        "double w[6])",
        [("w[%d]" % i, base_wrench[i]) for i in range(6)], inputs_all,
        "the wrench the world applies to the mechanism, world axes about the world origin,\n"
        "   [torque; force]: the momentum balance of the three bodies", cse_W)
    f_dW = emit_derivatives(
        "void hdrive_closed_form_base_wrench_derivatives(const hdrive_params *p, "
        "const double q[8],\n                                                const double "
        "qd[8], const double qdd[8],\n                                                "
        "double dw_dq[48], double dw_dqd[48])",
        cse_W, [("dw_dq", q), ("dw_dqd", qd)], 6, inputs_all,
        "d w_i / d q_j and d w_i / d qd_j at [8 i + j] of the base wrench w (qdd held)")

    text = "\n".join([
        "/*",
        " * hdrive_closed_form.c - GENERATED by examples/hdrive/gen_closed_form.py; do not edit.",
        " * Regenerate with `make closed-form`, i.e.",
        " *   python3 examples/hdrive/gen_closed_form.py > examples/hdrive/hdrive_closed_form.c",
        " * (needs python3 and SymPy, Debian package python3-sympy; generated with SymPy %s)."
        % sp.__version__,
        " *",
        " * The H-drive's equations of motion from Lagrange's equations, derived symbolically as",
        " * the paper's appendix D does: T (eq 5) and V (eq 6) from the positions (eqs 24-26),",
        " * rotations (eqs 19-22, 27-29) and angular velocities (eqs 30-32); M = coefficients",
        " * of qdd, H = the rest. q = [x_p y_p z_p theta_p psi_p phi_p y_LM phi_RM] (eq 23).",
        " * Common subexpressions are eliminated by sympy.cse; the inertia tensors are taken",
        " * as symmetric (upper triangle of J1, J2, J3). The base wrench is the momentum",
        " * balance of the three bodies; the derivatives d/dq, d/dqd (qdd held) of lambda and",
        " * of the base wrench differentiate the cse'd graphs forward: dtK_v = d tK / d v, and",
        " * ptK_s (poK_s) = the partial derivative of tK's (output K's) expression by its",
        " * symbol s.",
        " */",
        "#include <math.h>",
        "",
        "#include \"hdrive.h\"",
        "",
        f_M, f_H, f_L, f_dL, f_W, f_dW])
    if out_path:
        with open(out_path, "w") as f:
            f.write(text)
    else:
        sys.stdout.write(text)


if __name__ == "__main__":
    main()
