#!/usr/bin/env python3
"""Independent reference for spacecraft_two_arrays (issue 28): a pinned hub carrying two
beams under Eq. 71 with one weight b, T = T_1 + T_2 = tau - I_r thetaddot.

The model is the two-beam linear hybrid PDE in other unknowns than slewlab's: the hub angle
theta and each beam's deflection in its own frame as a Ritz series whose curvature is a
Legendre series, w_k''(s) = sum_j a_kj P_j(2 s / l_k - 1) (s from the root), so that each
clamp w(0) = w'(0) = 0 is built in and EI int w''^2 is diagonal. Mass integrals use Gauss
quadrature, exact for these polynomials; Kelvin-Voigt damping is C_k = eta_k K_k. The law
closes the loop algebraically: b tau = -(c theta + k thetadot) + (b - a) I_r thetaddot. The
closed loop z' = A z is solved exactly in time: z(t + h) = expm(A h) z(t) (scipy), with
h = 0.05 s. The root forces are each beam's S0 = EI (w''' + eta w'''_t), M0 = EI (w'' +
eta w''_t) at its root, from the Legendre series; the script checks that
sum_k (l0 S0_k - M0_k) equals tau - I_r thetaddot (printed).

None of slewlab's code is used: not its elements, its integrators or its loop. Two basis
sizes are computed; their difference bounds the table's own error.

Usage: scripts/beams_reference.py [--toml FILE]   (needs numpy and scipy; seconds)
"""
import argparse

import numpy as np
from numpy.polynomial import legendre as leg
from scipy.linalg import expm, eig

IR = 0.25
BEAMS = [
    dict(l0=0.1, l=1.0, EI=0.045, rhoA=0.2, eta=0.005),
    dict(l0=0.1, l=0.6, EI=0.02, rhoA=0.15, eta=0.005),
]
LAW = dict(a=1.0, b=21.0, c=0.3, k=0.55)
THETA0 = -np.pi / 3
H, T_END = 0.05, 30.0


def basis(n, L, x):
    """phi_j(s(x)) for the Legendre-curvature basis, at Legendre points x in [-1, 1]."""
    phi = np.zeros((n, len(x)))
    for j in range(n):
        c = np.zeros(j + 1)
        c[j] = 1.0
        c2 = leg.legint(c, m=2, lbnd=-1) * (L / 2) ** 2
        phi[j] = leg.legval(x, c2)
    return phi


def model(n):
    """M, C, K over (theta, a_1, a_2), and the root rows giving (M0, S0) per beam."""
    dim = 1 + n * len(BEAMS)
    m = np.zeros((dim, dim))
    k = np.zeros((dim, dim))
    c = np.zeros((dim, dim))
    m[0, 0] = IR
    roots = []
    for b_i, p in enumerate(BEAMS):
        L, l0, rhoA, EI = p["l"], p["l0"], p["rhoA"], p["EI"]
        x, wq = leg.leggauss(n + 8)
        s = L * (x + 1) / 2
        ws = L * wq / 2
        phi = basis(n, L, x)
        o = 1 + n * b_i
        sl = slice(o, o + n)
        m[0, 0] += rhoA * ((l0 + L) ** 3 - l0 ** 3) / 3
        m[0, sl] = m[sl, 0] = rhoA * (phi * (l0 + s)) @ ws
        m[sl, sl] = rhoA * (phi * ws) @ phi.T
        for j in range(n):
            kj = EI * (L / 2) * 2 / (2 * j + 1)
            k[o + j, o + j] = kj
            c[o + j, o + j] = p["eta"] * kj
        # w'' at the root is sum a_j P_j(-1); w''' = sum a_j P_j'(-1) 2 / L.
        curv = np.array([(-1.0) ** j for j in range(n)])
        shear = np.array([leg.legval(-1.0, leg.legder(np.eye(n)[j])) * 2 / L for j in range(n)])
        roots.append((sl, EI * curv, EI * shear, p["eta"], l0))
    return m, c, k, roots


def closed_loop(n):
    m, c, k, roots = model(n)
    a, b, cg, kg = (LAW[x] for x in "abck")
    dim = m.shape[0]
    # Each function scaled to unit mass: the curvature basis's w_j shrink like 1/j^2, and
    # unscaled the mass matrix's condition grows like n^8.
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


def history(n):
    A, roots, dim, d0 = closed_loop(n)
    a, b, cg, kg = (LAW[x] for x in "abck")
    E = expm(A * H)
    z = np.zeros(2 * dim)
    z[0] = THETA0 / d0
    steps = int(round(T_END / H))
    out = []
    worst_balance = 0.0
    for i in range(steps + 1):
        x, v = z[:dim], z[dim:]
        acc = A[dim:] @ z
        th, thd, thdd = d0 * x[0], d0 * v[0], d0 * acc[0]
        tau = -(cg * th + kg * thd) / b + (b - a) / b * IR * thdd
        row = dict(t=i * H, theta=th, tau=tau, beams=[])
        tsum = 0.0
        for sl, curv, shear, eta, l0 in roots:
            m0 = curv @ (x[sl] + eta * v[sl])
            s0 = shear @ (x[sl] + eta * v[sl])
            row["beams"].append((s0, m0))
            tsum += l0 * s0 - m0
        if i * H >= 0.05:
            worst_balance = max(worst_balance, abs(tsum - (tau - IR * thdd)) / 0.32)
        out.append(row)
        z = E @ z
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
    lo, _ = history(16)
    d_theta = max(abs(p["theta"] - q["theta"]) for p, q in zip(hi, lo))
    d_tau = max(abs(p["tau"] - q["tau"]) for p, q in zip(hi, lo) if p["t"] >= 0.05)
    d_root = max(
        abs(x - y)
        for p, q in zip(hi, lo) if p["t"] >= 0.05
        for bp, bq in zip(p["beams"], q["beams"]) for x, y in zip(bp, bq)
    )
    poles = slow_poles(24)
    poles_lo = slow_poles(16)
    d_pole = max(abs(p - q) / abs(p) for p, q in zip(poles, poles_lo))
    print(f"16 vs 24 functions a beam: theta {d_theta:.2e} rad, tau {d_tau:.2e} N m, root forces {d_root:.2e} (t >= 0.05 s); slow poles {d_pole:.2e} relative")
    print(f"root torques sum to tau - I_r thetaddot within {bal:.1e} of the peak torque")
    for p in poles:
        print(f"  pole {p.real:+.12e} {p.imag:+.12e}i")
    if args.toml:
        with open(args.toml, "w") as f:
            f.write("# spacecraft_two_arrays (issue 28): the two-beam linear hybrid PDE under Eq. 71, b = 21.\n")
            f.write("# Source: scripts/beams_reference.py (Legendre-curvature Ritz, 24 functions a beam, exact\n")
            f.write("# exponential in time; none of slewlab's code). S0, M0 in each beam's own frame.\n")
            f.write(f"[self_difference]  # 16 against 24 functions a beam\ntheta = {d_theta:.3e}\ntau = {d_tau:.3e}\nroot_forces = {d_root:.3e}\npoles = {d_pole:.3e}\n\n")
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
