#!/usr/bin/env python3
"""Independent reference for spacecraft_two_arrays (issue 28): a pinned hub carrying two
beams under Eq. 71 with one weight b, T = T_1 + T_2 = tau - I_r thetaddot.

The model is the two-beam linear hybrid PDE in other unknowns than slewlab's: the hub angle
theta and each beam's deflection in its own frame as a Ritz series whose curvature is a
Legendre series, w_k''(s) = sum_j a_kj P_j(2 s / l_k - 1) (s from the root), so that each
clamp w(0) = w'(0) = 0 is built in and EI int w''^2 is diagonal. Mass integrals use Gauss
quadrature, exact for these polynomials; Kelvin-Voigt damping is C_k = eta_k K_k. The law
closes the loop algebraically: b tau = -(c theta + k thetadot) + (b - a) I_r thetaddot. The
closed loop z' = A z is integrated by scipy's Radau at rtol 1e-12 with its exact Jacobian,
sampled every 0.05 s; the four slowest pole pairs are eigenvalues of A. The root forces are each beam's S0 = EI (w''' + eta w'''_t), M0 = EI (w'' +
eta w''_t) at its root, from the Legendre series; the script checks that
sum_k (l0 S0_k - M0_k) equals tau - I_r thetaddot (printed).

None of slewlab's code is used: not its elements, its integrators or its loop. Two basis
sizes are computed; their difference bounds the table's own error.

Usage: scripts/beams_reference.py [--toml FILE]   (needs numpy, scipy and mpmath; ~30 s)
"""
import argparse
from fractions import Fraction

import mpmath as mp

import numpy as np
from numpy.polynomial import legendre as leg
from scipy.integrate import solve_ivp
from scipy.linalg import eig

IR = 0.25
BEAMS = [
    dict(l0=0.1, l=1.0, EI=0.045, rhoA=0.2, eta=0.005),
    dict(l0=0.1, l=0.6, EI=0.02, rhoA=0.15, eta=0.005),
]
LAW = dict(a=1.0, b=21.0, c=0.3, k=0.55)
THETA0 = -np.pi / 3
H, T_END = 0.05, 30.0


def legendre_poly(j):
    """P_j(u) as exact rational coefficients of u^0..u^j."""
    p0, p1 = [Fraction(1)], [Fraction(0), Fraction(1)]
    if j == 0:
        return p0
    for m in range(1, j):
        # (m + 1) P_{m+1} = (2m + 1) u P_m - m P_{m-1}
        nxt = [Fraction(0)] * (m + 2)
        for i, c in enumerate(p1):
            nxt[i + 1] += Fraction(2 * m + 1, m + 1) * c
        for i, c in enumerate(p0):
            nxt[i] -= Fraction(m, m + 1) * c
        p0, p1 = p1, nxt
    return p1


def integrate_from_minus_one(p):
    """The antiderivative of p that vanishes at u = -1."""
    q = [Fraction(0)] + [c / (i + 1) for i, c in enumerate(p)]
    q[0] = -sum(c * (-1) ** i for i, c in enumerate(q))
    return q


def integral(p):
    """int_{-1}^{1} p du."""
    return sum(c * Fraction(2, i + 1) for i, c in enumerate(p) if i % 2 == 0)


def mul(p, q):
    r = [Fraction(0)] * (len(p) + len(q) - 1)
    for i, a in enumerate(p):
        for j, b in enumerate(q):
            r[i + j] += a * b
    return r


def model(n):
    """M, C, K over (theta, y_1, y_2), and the root rows giving (M0, S0) per beam.

    Each beam's curvature basis w_j'' = P_j(u), u = 2 s / l - 1, is first made orthonormal in
    its mass: the basis's mass matrix (exact rationals) has a condition number that grows
    like n^8 (2.4e8 at n = 32, scaled), which in double precision swamps the answer past
    n = 16. Its Cholesky factor L is taken in 60-digit arithmetic (mpmath), and the model is
    written in y = L^T a, where the beam's mass is the identity."""
    mp.mp.dps = 60
    W = [integrate_from_minus_one(integrate_from_minus_one(legendre_poly(j))) for j in range(n)]
    dim = 1 + n * len(BEAMS)
    m = np.zeros((dim, dim))
    k = np.zeros((dim, dim))
    c = np.zeros((dim, dim))
    m[0, 0] = IR
    roots = []
    for b_i, p in enumerate(BEAMS):
        L, l0, rhoA, EI = (mp.mpf(str(p[x])) for x in ("l", "l0", "rhoA", "EI"))
        h = L / 2
        mb = mp.matrix(n, n)
        for i in range(n):
            for j in range(i, n):
                v = integral(mul(W[i], W[j]))
                mb[i, j] = mb[j, i] = rhoA * h ** 5 * mp.mpf(v.numerator) / v.denominator
        # int (l0 + s) w_j ds with s = h (u + 1).
        lever = [l0 + h, h]
        coup = []
        for j in range(n):
            v0, v1 = integral(W[j]), integral(mul([Fraction(0), Fraction(1)], W[j]))
            coup.append(rhoA * h ** 3 * (lever[0] * mp.mpf(v0.numerator) / v0.denominator
                                        + lever[1] * mp.mpf(v1.numerator) / v1.denominator))
        kb = mp.diag([EI * h * mp.mpf(2) / (2 * j + 1) for j in range(n)])
        curv = mp.matrix([EI * (-1) ** j for j in range(n)])
        shear = mp.matrix([EI * mp.mpf(j * (j + 1)) / 2 * (-1) ** (j + 1) / h for j in range(n)])
        chol = mp.cholesky(mb)
        g = mp.inverse(chol)  # y = L^T a: a = G^T y
        ky = g * kb * g.T
        cy = g * mp.matrix(coup)
        o = 1 + n * b_i
        sl = slice(o, o + n)
        m[0, 0] += float(rhoA * ((l0 + L) ** 3 - l0 ** 3) / 3)
        m[0, sl] = m[sl, 0] = [float(x) for x in cy]
        m[sl, sl] = np.eye(n)
        k[sl, sl] = np.array(ky.tolist(), dtype=float)
        c[sl, sl] = p["eta"] * k[sl, sl]
        roots.append((sl, np.array([float(x) for x in g * curv]),
                      np.array([float(x) for x in g * shear]), p["eta"], p["l0"]))
    return m, c, k, roots


def closed_loop(n):
    m, c, k, roots = model(n)
    a, b, cg, kg = (LAW[x] for x in "abck")
    dim = m.shape[0]
    # Unit scaling of theta (the beams' coordinates are orthonormal already).
    d = 1 / np.sqrt(np.diag(m))
    m, c, k = (d[:, None] * x * d[None, :] for x in (m, c, k))
    roots = [(sl, curv * d[sl], shear * d[sl], eta, l0) for sl, curv, shear, eta, l0 in roots]
    me, ce, ke = m.copy(), c.copy(), k.copy()
    me[0, 0] -= (b - a) / b * IR * d[0] ** 2
    ce[0, 0] += kg / b * d[0] ** 2
    ke[0, 0] += cg / b * d[0] ** 2
    mi = np.linalg.inv(me)
    A = np.zeros((2 * dim, 2 * dim))
    A[:dim, dim:] = np.eye(dim)
    A[dim:, :dim] = -mi @ ke
    A[dim:, dim:] = -mi @ ce
    return A, roots, dim, d[0]
    # tau = -(c theta + k thetadot)/b + ((b - a)/b) I_r thetaddot enters the theta row.
    me[0, 0] -= (b - a) / b * IR
    ce[0, 0] += kg / b
    ke[0, 0] += cg / b
    mi = np.linalg.inv(me)
    A = np.zeros((2 * dim, 2 * dim))
    A[:dim, dim:] = np.eye(dim)
    A[dim:, :dim] = -mi @ ke
    A[dim:, dim:] = -mi @ ce
    return A, roots, dim


def history(n, rtol=1e-12):
    """The closed loop's response from theta(0) = THETA0, every H seconds: scipy's Radau
    (implicit, so the beams' stiff Kelvin-Voigt modes, up to 7e8 1/s at n = 32, cost it no
    accuracy; expm(A h) loses eps ||A h|| a step to them) with the constant Jacobian A."""
    A, roots, dim, d0 = closed_loop(n)
    a, b, cg, kg = (LAW[x] for x in "abck")
    z0 = np.zeros(2 * dim)
    z0[0] = THETA0 / d0
    steps = int(round(T_END / H))
    ts = np.arange(steps + 1) * H
    sol = solve_ivp(lambda t, z: A @ z, (0.0, ts[-1]), z0, method="Radau", t_eval=ts, jac=A,
                    rtol=rtol, atol=1e-15 * abs(THETA0 / d0))
    if sol.status != 0:
        raise SystemExit(f"Radau failed: {sol.message}")
    out = []
    worst_balance = 0.0
    for i, t in enumerate(ts):
        z = sol.y[:, i]
        x, v = z[:dim], z[dim:]
        acc = A[dim:] @ z
        th, thd, thdd = d0 * x[0], d0 * v[0], d0 * acc[0]
        tau = -(cg * th + kg * thd) / b + (b - a) / b * IR * thdd
        row = dict(t=t, theta=th, tau=tau, beams=[])
        tsum = 0.0
        for sl, curv, shear, eta, l0 in roots:
            m0 = curv @ (x[sl] + eta * v[sl])
            s0 = shear @ (x[sl] + eta * v[sl])
            row["beams"].append((s0, m0))
            tsum += l0 * s0 - m0
        if t >= 0.05:
            worst_balance = max(worst_balance, abs(tsum - (tau - IR * thdd)) / 0.32)
        out.append(row)
    return out, worst_balance


def slow_poles(n, count=4):
    A = closed_loop(n)[0]
    w = eig(A, right=False)
    w = w[w.imag > 0]
    return w[np.argsort(np.abs(w))][:count]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--toml", help="write the table here")
    args = ap.parse_args()
    hi, bal = history(24)
    # The other resolution: fewer functions and a looser tolerance, so that the difference
    # bounds both the basis's and the integrator's error.
    lo, _ = history(16, rtol=1e-11)
    d_theta = max(abs(p["theta"] - q["theta"]) for p, q in zip(hi, lo))
    d_tau = max(abs(p["tau"] - q["tau"]) for p, q in zip(hi, lo) if p["t"] >= 0.05)
    d_root = max(
        abs(x - y)
        for p, q in zip(hi, lo) if p["t"] >= 0.05
        for bp, bq in zip(p["beams"], q["beams"]) for x, y in zip(bp, bq)
    )
    # Eigenvalues lose eps ||A|| to the stiff modes: the smaller basis gives the poles.
    poles = slow_poles(16)
    poles_lo = slow_poles(12)
    d_pole = max(abs(p - q) / abs(p) for p, q in zip(poles, poles_lo))
    print(f"16 functions at rtol 1e-11 vs 24 at 1e-12: theta {d_theta:.2e} rad, tau {d_tau:.2e} N m, root forces {d_root:.2e} (t >= 0.05 s); slow poles {d_pole:.2e} relative")
    print(f"root torques sum to tau - I_r thetaddot within {bal:.1e} of the peak torque")
    for p in poles:
        print(f"  pole {p.real:+.12e} {p.imag:+.12e}i")
    if args.toml:
        with open(args.toml, "w") as f:
            f.write("# spacecraft_two_arrays (issue 28): the two-beam linear hybrid PDE under Eq. 71, b = 21.\n")
            f.write("# Source: scripts/beams_reference.py (Legendre-curvature Ritz, 24 functions a beam, scipy's\n")
            f.write("# Radau at rtol 1e-12; none of slewlab's code). S0, M0 in each beam's own frame.\n")
            f.write(f"[self_difference]  # 16 functions at rtol 1e-11 against 24 at 1e-12; poles: 12 against 16\ntheta = {d_theta:.3e}\ntau = {d_tau:.3e}\nroot_forces = {d_root:.3e}\npoles = {d_pole:.3e}\n\n")
            f.write("[poles]  # the four slowest closed-loop pole pairs (upper half-plane), 1/s\n")
            f.write("re = [" + ", ".join(repr(float(p.real)) for p in poles) + "]\n")
            f.write("im = [" + ", ".join(repr(float(p.imag)) for p in poles) + "]\n\n")
            f.write(f"[history]  # every {H} s over 0-{T_END} s\n")
            for key, get in [
                ("t", lambda r: r["t"]),
                ("theta", lambda r: r["theta"]),
                ("tau", lambda r: r["tau"]),
                ("s0_1", lambda r: r["beams"][0][0]),
                ("m0_1", lambda r: r["beams"][0][1]),
                ("s0_2", lambda r: r["beams"][1][0]),
                ("m0_2", lambda r: r["beams"][1][1]),
            ]:
                f.write(f"{key} = [" + ", ".join(repr(float(get(r))) for r in hi) + "]\n")


if __name__ == "__main__":
    main()
