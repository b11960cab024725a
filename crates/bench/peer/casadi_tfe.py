#!/usr/bin/env python3
"""The CasADi peer of optcon's bench.

Builds the temporal-finite-element transcription of one problem in CasADi
and solves it with CasADi's Ipopt (MUMPS), so that the bench can race
optcon against the tool most of our users would otherwise write by hand.

The transcription is built here from the model's data, independently of
optcon's Rust code: cubic Hermite states, linear controls, the inverse
dynamics collocated at the two Gauss points of every interval, and the
five quadratic costs integrated exactly. What comes from optcon, so that
both solve the same problem from the same start, is data only: the
problem sizes, the chain (segments, masses, inertias, the angle map,
gravity, point masses and forces), the action matrix E_c, the variable
bounds (prescribed values and restrictions), the general linear rows, the
point bands (a named point's coordinates within bounds at stations), the
reaction bounds (a component of a joint's reaction within bounds at every
Gauss point), the initial guess and Ipopt's options.

Form: the inverse dynamics are one SX function, the residual at each Gauss
point a mapped SX function over the intervals, the costs a mapped SX
function too, the rest an MX graph (see FORMS for the variants, measured in
vendor-notes.md); exact first and second derivatives come from CasADi's
algorithmic differentiation.

Usage: casadi_tfe.py PROBLEM.json   (the result is one JSON object on stdout)
"""

import json
import resource
import sys
import time

import casadi as ca
import numpy as np

FORMAT = 1
# How the NLP is handed to Ipopt: "mx", an MX graph around the mapped SX
# functions (the default: the fastest in total, build plus solve, at every
# grid measured); "thread", the same with the maps evaluated on 2 threads;
# "expand", the whole NLP expanded to one SX graph (fast to evaluate, slow to
# build); "jit", the MX form compiled to C with the system's compiler.
FORMS = ("mx", "thread", "expand", "jit")
GAUSS2 = (0.5 - np.sqrt(3.0) / 6.0, 0.5 + np.sqrt(3.0) / 6.0)
# Three-point Gauss-Legendre on [0, 1]: exact for the quartic v(xi)^2.
GAUSS3 = (
    (0.5 - np.sqrt(15.0) / 10.0, 5.0 / 18.0),
    (0.5, 8.0 / 18.0),
    (0.5 + np.sqrt(15.0) / 10.0, 5.0 / 18.0),
)
# Hermite shape functions H1..H4 as coefficients of 1, xi, xi^2, xi^3.
HERMITE = ((1.0, 0.0, -3.0, 2.0), (0.0, 1.0, -2.0, 1.0), (0.0, 0.0, 3.0, -2.0), (0.0, 0.0, -1.0, 1.0))


def cubic(c, xi, order):
    """The `order`-th derivative in xi of the cubic with coefficients c at xi."""
    c = list(c)
    for _ in range(order):
        c = [c[1], 2.0 * c[2], 3.0 * c[3], 0.0]
    return ((c[3] * xi + c[2]) * xi + c[1]) * xi + c[0]


def state_weights(xi, h):
    """Weights of (q^j, qdot^j, q^j+1, qdot^j+1) giving q, v, a, jerk at xi."""
    out = []
    for order in range(4):
        row = []
        for s, hs in enumerate(HERMITE):
            scale = h if s % 2 == 1 else 1.0
            row.append(scale * cubic(hs, xi, order) / h**order)
        out.append(row)
    return out


def bound(x, missing):
    """A bound from the problem file, where JSON's null stands for an infinite one."""
    return missing if x is None else float(x)


def kinematics(chain, nd, q):
    """The segment angles at q and the position of a point fixed on a segment."""
    segs = chain["segments"]
    ns = len(segs)
    amap = np.array(chain["angle_map"], dtype=float).reshape(ns, nd)
    theta = [ca.dot(ca.DM(amap[k]), q) + chain["angle_offset"][k] for k in range(ns)]
    joints = [ca.DM(chain["base"])]
    for k, seg in enumerate(segs):
        joints.append(joints[k] + seg["length"] * ca.vertcat(ca.cos(theta[k]), ca.sin(theta[k])))

    def position(segment, local):
        e = ca.vertcat(ca.cos(theta[segment]), ca.sin(theta[segment]))
        n = ca.vertcat(-ca.sin(theta[segment]), ca.cos(theta[segment]))
        return joints[segment] + local[0] * e + local[1] * n

    return amap, position


def inverse_dynamics(chain, nd):
    """ID(q, v, a) = M(q) a + f(q, v) - p(q) of the planar chain, by virtual power."""
    q, v, a = (ca.SX.sym(n, nd) for n in ("q", "v", "a"))
    segs = chain["segments"]
    amap, position = kinematics(chain, nd, q)

    gravity = ca.DM(chain["gravity"])
    out = ca.SX.zeros(nd)
    bodies = [(k, s["com"], s["mass"]) for k, s in enumerate(segs)]
    bodies += [(p["segment"], p["local"], p["mass"]) for p in chain["point_masses"]]
    for segment, local, mass in bodies:
        if mass == 0.0:
            continue
        pos = position(segment, local)
        jac = ca.jacobian(pos, q)
        acc = ca.mtimes(ca.jacobian(ca.mtimes(jac, v), q), v) + ca.mtimes(jac, a)
        out += ca.mtimes(jac.T, mass * (acc - gravity))
    for k, seg in enumerate(segs):
        row = ca.DM(amap[k])
        out += row * (seg["inertia"] * ca.dot(row, a))
    for pf in chain["point_forces"]:
        jac = ca.jacobian(position(pf["segment"], pf["local"]), q)
        out -= ca.mtimes(jac.T, ca.DM(pf["force"]))
    return ca.Function("inverse_dynamics", [q, v, a], [ca.simplify(out)])


def joint_reaction(chain, nd, segment):
    """The force the proximal joint of `segment` exerts on it, holding that
    segment and everything beyond it: the sum of m (r'' - g) over those
    bodies minus the point forces applied to them (world axes)."""
    q, v, a = (ca.SX.sym(n, nd) for n in ("q", "v", "a"))
    segs = chain["segments"]
    _, position = kinematics(chain, nd, q)
    gravity = ca.DM(chain["gravity"])
    total = ca.SX.zeros(2)
    bodies = [(k, s["com"], s["mass"]) for k, s in enumerate(segs)]
    bodies += [(p["segment"], p["local"], p["mass"]) for p in chain["point_masses"]]
    for seg, local, mass in bodies:
        if seg < segment or mass == 0.0:
            continue
        pos = position(seg, local)
        jac = ca.jacobian(pos, q)
        acc = ca.mtimes(ca.jacobian(ca.mtimes(jac, v), q), v) + ca.mtimes(jac, a)
        total += mass * (acc - gravity)
    for pf in chain["point_forces"]:
        if pf["segment"] >= segment:
            total -= ca.DM(pf["force"])
    return ca.Function("joint_reaction", [q, v, a], [total])


def interval_states(uL, uR, nd, w):
    """q, v, a, jerk at one point of an interval from the end states (q1, v1, q2, v2, ...)."""
    qs = [[], [], [], []]
    for i in range(nd):
        slots = (uL[2 * i], uL[2 * i + 1], uR[2 * i], uR[2 * i + 1])
        for order in range(4):
            qs[order].append(sum(w[order][s] * slots[s] for s in range(4)))
    return [ca.vertcat(*x) for x in qs]


def build(p):
    form = p.get("form", "mx")
    if form not in FORMS:
        sys.exit(f"casadi_tfe.py: unknown form {form!r} (expected one of {', '.join(FORMS)})")
    nt, nk, nd, nc = p["nt"], p["nk"], p["nd"], p["nc"]
    T = p["duration"]
    h, hc = T / nt, T / (nk - 1)
    nq = 2 * nd * (nt + 1)
    n = nq + nc * nk
    weights = p["weights"]
    ident = inverse_dynamics(p["chain"], nd)
    E = ca.DM(np.array(p["actuation"], dtype=float).reshape(nd, nc))

    uL, uR, c = ca.SX.sym("uL", 2 * nd), ca.SX.sym("uR", 2 * nd), ca.SX.sym("c", nc)
    z = ca.MX.sym("z", n)
    Qm = ca.reshape(z[:nq], 2 * nd, nt + 1)
    Cm = ca.reshape(z[nq:], nc, nk)
    QL, QR = Qm[:, :nt], Qm[:, 1:]

    residuals = []
    for xi in GAUSS2:
        q, v, a, _ = interval_states(uL, uR, nd, state_weights(xi, h))
        point = ca.Function("collocation", [uL, uR, c], [ident(q, v, a) - ca.mtimes(E, c)])
        # The control at this Gauss point of every interval, c(t) = (1 - s) C^k + s C^k+1.
        entries = {}
        for j in range(nt):
            x = (j + xi) * h / hc
            k = min(max(int(np.floor(x)), 0), nk - 2)
            s = x - k
            entries[(k, j)] = entries.get((k, j), 0.0) + 1.0 - s
            entries[(k + 1, j)] = entries.get((k + 1, j), 0.0) + s
        keys = sorted(entries, key=lambda kj: (kj[1], kj[0]))
        interp = ca.DM(
            ca.Sparsity.triplet(nk, nt, [k for k, _ in keys], [j for _, j in keys]),
            [entries[kj] for kj in keys],
        )
        cg = ca.mtimes(Cm, interp)
        mapped = point.map(nt, "thread", 2) if form == "thread" else point.map(nt)
        residuals.append(mapped(QL, QR, cg))
    # Rows interval by interval, Gauss point by Gauss point, as optcon orders them.
    g = [ca.vec(ca.vertcat(*residuals))]
    lbg = [np.zeros(2 * nd * nt)]
    ubg = [np.zeros(2 * nd * nt)]

    rows = p["linear_rows"]
    if rows:
        ri, ci, vals = [], [], []
        for r, row in enumerate(rows):
            for idx, coef in row["terms"]:
                ri.append(r)
                ci.append(idx)
                vals.append(coef)
        # DM.triplet pairs each value with its (row, column); a Sparsity
        # built from unsorted triplets would take the values in its own
        # column-major order instead.
        A = ca.DM.triplet(ri, ci, ca.DM(vals), len(rows), n)
        g.append(ca.mtimes(A, z))
        lbg.append(np.array([bound(r["lower"], -np.inf) for r in rows]))
        ubg.append(np.array([bound(r["upper"], np.inf) for r in rows]))

    # Point bands: a point's coordinates within bounds at stations, the
    # station's q being rows 0, 2, 4, ... of its column of Q.
    for band in p.get("point_bands", []):
        qs = ca.SX.sym("q", nd)
        _, position = kinematics(p["chain"], nd, qs)
        pos = position(band["segment"], band["local"])
        rows_fn = ca.Function("band", [qs], [ca.vertcat(*[pos[c] for c in band["components"]])])
        stations = band["stations"]
        if not stations:
            continue
        values = rows_fn.map(len(stations))(Qm[0::2, stations])
        g.append(ca.vec(values))
        k = len(stations)
        lbg.append(np.tile(np.array([bound(x, -np.inf) for x in band["lower"]]), k))
        ubg.append(np.tile(np.array([bound(x, np.inf) for x in band["upper"]]), k))

    # Reaction bounds at every Gauss point, ordered as the equilibrium rows.
    for rb in p.get("reaction_bounds", []):
        reaction = joint_reaction(p["chain"], nd, rb["segment"])
        per_point = []
        for xi in GAUSS2:
            q, v, a, _ = interval_states(uL, uR, nd, state_weights(xi, h))
            f = ca.Function("reaction", [uL, uR], [reaction(q, v, a)[rb["component"]]])
            per_point.append(f.map(nt)(QL, QR))
        g.append(ca.vec(ca.vertcat(*per_point)))
        lbg.append(np.full(2 * nt, bound(rb["lower"], -np.inf)))
        ubg.append(np.full(2 * nt, bound(rb["upper"], np.inf)))

    # The five costs, exactly (thesis Eqs. 2.21-2.27).
    f = 0
    Ca, Cb = Cm[:, :-1], Cm[:, 1:]
    if weights[0]:
        f += weights[0] * hc / 6.0 * ca.sum1(ca.sum2(Ca * Ca + Ca * Cb + Cb * Cb))
    if weights[1]:
        f += weights[1] * 0.5 / hc * ca.sum1(ca.sum2((Cb - Ca) ** 2))
    if any(weights[2:]):
        term = 0
        _, _, a0, jerk = interval_states(uL, uR, nd, state_weights(0.0, h))
        _, _, a1, _ = interval_states(uL, uR, nd, state_weights(1.0, h))
        if weights[2]:
            term += weights[2] * 0.5 * h * ca.sumsqr(jerk)
        if weights[3]:
            term += weights[3] * h / 6.0 * ca.sum1(a0 * a0 + a0 * a1 + a1 * a1)
        if weights[4]:
            for xi, wg in GAUSS3:
                _, vg, _, _ = interval_states(uL, uR, nd, state_weights(xi, h))
                term += weights[4] * 0.5 * h * wg * ca.sumsqr(vg)
        per = ca.Function("interval_cost", [uL, uR], [term])
        f += ca.sum2(per.map(nt)(QL, QR))

    nlp = {"x": z, "f": f, "g": ca.vertcat(*g)}
    opts = {"ipopt": dict(p["ipopt_options"]), "print_time": False, "expand": form == "expand"}
    if form == "jit":
        opts.update(jit=True, compiler="shell", jit_options={"flags": ["-O1"], "verbose": False})
    opts["ipopt"].setdefault("print_level", 0)
    opts["ipopt"]["sb"] = "yes"
    solver = ca.nlpsol("peer", "ipopt", nlp, opts)
    bounds = {
        "lbx": np.array([bound(x, -np.inf) for x in p["x_lower"]]),
        "ubx": np.array([bound(x, np.inf) for x in p["x_upper"]]),
        "lbg": np.concatenate(lbg),
        "ubg": np.concatenate(ubg),
    }
    return solver, bounds, n


def sparsity_counts(solver):
    """Non-zeros of the constraint Jacobian and of one triangle of the Lagrangian's Hessian."""
    try:
        jac = solver.get_function("nlp_jac_g").sparsity_out(1).nnz()
        hess = solver.get_function("nlp_hess_l").sparsity_out(0)
        tri = ca.Sparsity.lower(hess.size1())
        return jac, hess.intersect(tri).nnz() if hess.is_symmetric() else hess.nnz()
    except Exception:  # the names are CasADi internals: report nothing rather than fail
        return None, None


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    with open(sys.argv[1]) as fh:
        p = json.load(fh)
    if p.get("format") != FORMAT:
        sys.exit(f"casadi_tfe.py: problem format {p.get('format')}, expected {FORMAT}")
    t0 = time.perf_counter()
    solver, bounds, n = build(p)
    build_s = time.perf_counter() - t0
    t1 = time.perf_counter()
    sol = solver(x0=np.array(p["initial"]), **bounds)
    solve_s = time.perf_counter() - t1
    stats = solver.stats()
    jac_nnz, hess_nnz = sparsity_counts(solver)
    z = np.array(sol["x"]).flatten()
    result = {
        "format": FORMAT,
        "casadi": ca.__version__,
        "form": p.get("form", "mx"),
        "status": stats.get("return_status", "unknown"),
        "success": bool(stats.get("success", False)),
        "iterations": int(stats.get("iter_count", -1)),
        "build_s": build_s,
        "solve_s": solve_s,
        "objective": float(sol["f"]),
        "n_vars": n,
        "n_constraints": int(solver.size1_out("g")),
        "jac_nnz": jac_nnz,
        "hess_nnz": hess_nnz,
        # ru_maxrss is in KiB on Linux.
        "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "z": z.tolist() if p.get("return_solution", True) else None,
    }
    json.dump(result, sys.stdout)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
