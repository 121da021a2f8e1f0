#!/usr/bin/env python3
"""Independent reference for the sampled loop of fig4 (issue 18): the largest stable sample
period of Eq. 71 under a zero-order hold, with and without a computation delay, and the
sampled poles at Ts = 0.02 s.

The model is the linear hybrid PDE slewlab discretizes, in other unknowns: the hub angle
theta and the beam's deflection in the hub frame written as a Ritz series whose curvature is
a Legendre series, w''(s) = sum_j a_j P_j(2 s/l - 1), so that the clamp w(0) = w'(0) = 0 is
built in and the stiffness EI int w''^2 is diagonal. Mass integrals use Gauss quadrature,
exact for these polynomials. Kelvin-Voigt damping is C = eta K. The generalized eigenproblem
(K, M) (scipy.linalg.eigh) gives the modes; each mode's exponential over a period and its
response to a held torque come from scipy.linalg.expm of the 3 x 3 augmented matrix, and a
check integrates the Ritz equations over one period with scipy's Radau at rtol 1e-12 and
compares (printed).

The loop: at t_k the law reads theta, thetadot and T = tau - I_r thetaddot at t_k-, with
the torque of the interval before still applied. Its output
tau_k = -(1/a) [c theta + k thetadot + (b - a) T] takes effect at t_k + d. Over a period the
plant sees tau_{k-1} for d and tau_k for Ts - d. The transition matrix of
(x, tau_{k-1}[, tau_{k-2}]) gives the poles (numpy.linalg.eigvals). The stability limit is
the first period at which the spectral radius reaches 1: a uniform scan from d in steps of
0.5 ms, then bisection to 1e-10 relative.

None of slewlab's code is used: not its elements, its modal closed forms or its loop
algebra. Two basis sizes are computed; their difference bounds the table's own error.

Usage: scripts/sampled_reference.py [--toml FILE]   (needs numpy and scipy; ~1 minute)
"""
import argparse

import numpy as np
from numpy.polynomial import legendre as leg
from scipy.integrate import solve_ivp
from scipy.linalg import eigh, expm

PLANT = dict(Ir=0.25, l0=0.1, l=1.0, EI=0.045, rhoA=0.2, eta=0.005)
LAW = dict(a=1.0, b=21.0, c=0.3, k=0.55)


def ritz(n, p=PLANT):
    """M, K over (theta, a_0..a_{n-1})."""
    L, l0, rhoA, EI = p["l"], p["l0"], p["rhoA"], p["EI"]
    x, wq = leg.leggauss(n + 8)
    s = L * (x + 1) / 2
    ws = L * wq / 2
    phi = np.zeros((n, len(x)))
    for j in range(n):
        c = np.zeros(j + 1)
        c[j] = 1.0
        # w = int_0^s int_0^s' P_j: two antiderivatives from -1, each scaled by l/2.
        c2 = leg.legint(c, m=2, lbnd=-1) * (L / 2) ** 2
        phi[j] = leg.legval(x, c2)
    m = np.zeros((n + 1, n + 1))
    m[0, 0] = p["Ir"] + rhoA * ((l0 + L) ** 3 - l0 ** 3) / 3
    m[0, 1:] = m[1:, 0] = rhoA * (phi * (l0 + s)) @ ws
    m[1:, 1:] = rhoA * (phi * ws) @ phi.T
    k = np.zeros((n + 1, n + 1))
    for j in range(n):
        k[1 + j, 1 + j] = EI * (L / 2) * 2 / (2 * j + 1)
    return m, k


class Loop:
    def __init__(self, n, p=PLANT, law=LAW):
        self.p, self.law = p, law
        m, k = ritz(n, p)
        self.m, self.k = m, k
        w2, vecs = eigh(k, m)
        w2[0] = max(w2[0], 0.0)
        if abs(w2[0]) > 1e-9 * w2[1]:
            raise SystemExit("the first mode is not the rigid rotation")
        w2[0] = 0.0
        self.w2, self.phi = w2, vecs
        self.pth = vecs[0]  # theta's weight and the torque's participation
        self.c = p["eta"] * w2
        # T = tau - I_r thetaddot, thetaddot = g . (e_theta tau - C qdot - K q), g = M^-1 e_theta.
        g = np.linalg.solve(m, np.eye(n + 1)[0])
        self.t_tau = 1 - p["Ir"] * g[0]
        kf = k @ vecs
        self.t_eta = p["Ir"] * (g @ kf)  # on eta
        self.t_etad = p["Ir"] * p["eta"] * (g @ kf)  # on etadot

    def mode(self, i, t):
        """(e^{A t}, Gamma(t) B) of mode i over t."""
        a = np.array([[0.0, 1.0, 0.0], [-self.w2[i], -self.c[i], self.pth[i]], [0.0, 0.0, 0.0]])
        e = expm(a * t)
        return e[:2, :2], e[:2, 2]

    def plant_over(self, t):
        n = len(self.w2)
        f = np.zeros((2 * n, 2 * n))
        g = np.zeros(2 * n)
        for i in range(n):
            fi, gi = self.mode(i, t)
            f[2 * i:2 * i + 2, 2 * i:2 * i + 2] = fi
            g[2 * i:2 * i + 2] = gi
        return f, g

    def transition(self, ts, d):
        n = len(self.w2)
        full = d >= ts
        nt = 2 if full else 1
        dim = 2 * n + nt
        f, _ = self.plant_over(ts)
        f_rest, g_rest = self.plant_over(ts - d)
        _, g_d = self.plant_over(d)
        old = f_rest @ g_d
        # Sensor rows over z = (eta_0, etad_0, eta_1, ..., tau_{k-1}[, tau_{k-2}]).
        th = np.zeros(dim)
        rate = np.zeros(dim)
        tt = np.zeros(dim)
        th[0:2 * n:2] = self.pth
        rate[1:2 * n:2] = self.pth
        tt[0:2 * n:2] = self.t_eta
        tt[1:2 * n:2] = self.t_etad
        tt[2 * n + (1 if full else 0)] = self.t_tau
        a, b, c, k = (self.law[x] for x in "abck")
        kz = -(c * th + k * rate + (b - a) * tt) / a
        z = np.zeros((dim, dim))
        z[:2 * n, :2 * n] = f
        z[:2 * n, 2 * n] += old
        z[:2 * n, :] += np.outer(g_rest, kz)
        z[2 * n, :] = kz
        if full:
            z[2 * n + 1, 2 * n] = 1.0
        return z

    def poles(self, ts, d):
        z = np.linalg.eigvals(self.transition(ts, d))
        return z[np.argsort(-np.abs(z), kind="stable")]

    def rho(self, ts, d):
        return np.abs(np.linalg.eigvals(self.transition(ts, d))).max()

    def limit(self, d, step=5e-4, hi=1.0):
        prev = d
        ts = d + step
        while ts <= hi:
            if self.rho(ts, d) >= 1.0:
                a, b = prev, ts
                while b - a > 1e-10 * b:
                    mid = 0.5 * (a + b)
                    if self.rho(mid, d) >= 1.0:
                        b = mid
                    else:
                        a = mid
                return b
            prev = ts
            ts += step
        return None

    def check_against_integration(self, t=0.02):
        """The modal exponential against Radau on the Ritz equations over one period, from a
        state with every mode excited and a unit held torque: the largest difference in
        (theta, thetadot)."""
        n = len(self.w2)
        m, k = self.m, self.k
        cm = self.p["eta"] * k
        rng = np.random.default_rng(1)
        eta0 = rng.standard_normal(2 * n) * 1e-3
        q0, v0 = self.phi @ eta0[0::2], self.phi @ eta0[1::2]
        minv = np.linalg.inv(m)
        e0 = np.eye(n)[0]

        def rhs(_, y):
            q, v = y[:n], y[n:]
            return np.concatenate([v, minv @ (e0 - cm @ v - k @ q)])

        jac = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ k, -minv @ cm]])
        sol = solve_ivp(rhs, (0, t), np.concatenate([q0, v0]), method="Radau", jac=jac,
                        rtol=1e-12, atol=1e-15)
        f, g = self.plant_over(t)
        eta1 = f @ eta0 + g
        th, rate = self.phi[0] @ eta1[0::2], self.phi[0] @ eta1[1::2]
        y = sol.y[:, -1]
        return max(abs(th - y[0]), abs(rate - y[n]))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--toml", help="write the reference table here")
    ap.add_argument("--levels", default="16,24", help="two basis sizes, coarse,fine")
    args = ap.parse_args()
    n1, n2 = (int(x) for x in args.levels.split(","))
    loops = [Loop(n1), Loop(n2)]
    for lp, n in zip(loops, (n1, n2)):
        print(f"basis {n}: torque feedthrough to T {lp.t_tau:.3e}; "
              f"expm against Radau over 0.02 s: {lp.check_against_integration():.2e}")
    cases = []
    for d in (0.0, 0.01):
        lims = [lp.limit(d) for lp in loops]
        cases.append((d, lims[1], abs(lims[1] - lims[0])))
        print(f"delay {d}: max stable period {lims[1]:.12e} s (basis {n1}: {lims[0]:.12e}; "
              f"relative difference {abs(lims[1] - lims[0]) / lims[1]:.2e})")
    ts = 0.02
    sel = []
    for lp in loops:
        z = lp.poles(ts, 0.0)
        sel.append([x for x in z if x.imag >= 0][:3])
    pd = max(abs(a - b) for a, b in zip(*sel))
    for x in sel[1]:
        print(f"pole at Ts = {ts}: {x.real:+.15e} {x.imag:+.15e}i  |z| = {abs(x):.15e}")
    print(f"poles: largest difference between the bases {pd:.2e}")
    if args.toml:
        with open(args.toml, "w") as f:
            f.write("# Independent reference for the sampled loop of fig4 (Eq. 71, b = 21, ZOH, T at t_k-)\n")
            f.write("# Generated by scripts/sampled_reference.py (see its docstring): a Ritz model of the\n")
            f.write("# linear hybrid PDE (curvature in Legendre polynomials), scipy expm per mode.\n")
            f.write(f'source = "scripts/sampled_reference.py --levels {n1},{n2}"\n')
            f.write(f"basis = {n2}\n")
            for d, lim, diff in cases:
                f.write("\n[[limit]]\n")
                f.write(f"delay = {d}\n")
                f.write(f"max_stable_period = {lim:.15e}\n")
                f.write(f"# |difference from basis {n1}|, a bound on the table's own error\n")
                f.write(f"self_difference = {diff:.3e}\n")
            f.write(f"\n[poles]\nsample_period = {ts}\ndelay = 0.0\n")
            f.write(f"# largest |difference| from basis {n1}\nself_difference = {pd:.3e}\n")
            f.write("# the three of largest modulus, one per conjugate pair (Im >= 0): [re, im]\n")
            f.write("z = [" + ", ".join(f"[{x.real:.15e}, {x.imag:.15e}]" for x in sel[1]) + "]\n")
        print(f"wrote {args.toml}")


if __name__ == "__main__":
    main()
