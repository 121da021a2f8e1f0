#!/usr/bin/env python3
"""Independent time-domain references for slewlab's geometrically exact hub-beam (issue 17):
a spectral Ritz model in strain coordinates, integrated by scipy's adaptive Runge-Kutta codes.

The model is the continuum slewlab discretizes, written in other unknowns. The beam's
centreline in the hub frame, from its root at x = l0, follows from its stretch eps(s) and
the angle phi(s) of its tangent:

    R(s) = (l0, 0) + int_0^s (1 + eps) (cos phi, sin phi) ds',

so the clamp (phi(0) = 0, R(0) = (l0, 0)) is built in and the root may stretch. The strain
energy is 1/2 int EA eps^2 + 1/2 int EI phi'^2: phi' is Reissner's curvature r' x r'' / |r'|^2,
the measure slewlab uses. The Kelvin-Voigt forces are EA eta_a eps_t and EI eta phi'_t. The
kinetic energy is 1/2 I_r thetadot^2 + 1/2 int rhoA |v|^2 with v = R_t + thetadot z x R the
absolute velocity. Lagrange's equations follow by virtual work on the absolute acceleration

    A = R_tt + 2 thetadot z x R_t + thetaddot z x R - thetadot^2 R.

Where slewlab has Hermite finite elements on the displacements (u, w), a band solver and its
own discrete-gradient midpoint step, this has global Legendre polynomials (phi' and eps in
P_0..P_{n-1}), Gauss quadrature with a spectral integration matrix for the nested integrals
R(s), dense algebra, and scipy's adaptive integrators at tight tolerances: DOP853 for Kane's
undamped beam, and for fig4's
moderately stiff damped one. The hub torque of
a law is closed through T = tau - I_r thetaddot = int rhoA (z x R) . A, the rate of the
beam's angular momentum, not through a reaction recovery.

Cases:
    kane  Kane, Ryan and Banerjee's (1987) spin-up (scenario spinup_kane): the tip deflection
          in the hub frame, Y(L), every 0.1 s over 0-20 s.
    fig4  fig4_nonlinear: the constant-gain law, Eq. 71, on the free hub; theta every 0.25 s
          over 0-30 s.
    two   spacecraft_two_arrays_nonlinear (issue 28): fig4's beam and a shorter one on the
          pinned hub under the same law; theta and both tip deflections every 0.25 s.
    free  spacecraft_free (issue 28): the same two beams on a free hub of 2 kg, its
          translation a degree of freedom; theta, the hub centre and both tip deflections.

Each case runs at two resolutions (nphi, neps, quadrature nodes, rtol), in parallel, and
prints the largest difference between them, which bounds the coarser run's error and so,
conservatively, the finer one's. With --toml FILE it writes the finer run as a reference
table. Measured here, both levels at once on 2 cores: kane 7 minutes, fig4 9 minutes.

Usage: scripts/ritz_reference.py kane|fig4|two|free [--toml FILE]   (needs numpy and scipy)
"""
import argparse
import sys
import time
from multiprocessing import Pool

import numpy as np
from numpy.polynomial import legendre as leg
from scipy.integrate import solve_ivp


class Beam:
    """The Ritz model: n_phi angle and n_eps stretch functions, m Gauss nodes."""

    def __init__(self, p, n_phi, n_eps, m):
        self.p = p
        L = p["l"]
        x, w = leg.leggauss(m)
        self.s = L * (x + 1) / 2
        self.w = L * w / 2
        # Legendre values P_k(x_i) and antiderivatives int_{-1}^{x_i} P_k.
        P = leg.legvander(x, m)  # m x (m+1): P_k(x_i)
        I = np.empty((m, m))
        I[:, 0] = x + 1
        for k in range(1, m):
            I[:, k] = (P[:, k + 1] - P[:, k - 1]) / (2 * k + 1)
        # Values at the nodes -> Legendre coefficients (exact to degree m - 1) -> int_0^s.
        C = ((2 * np.arange(m) + 1) / 2)[:, None] * (P[:, :m].T * w[None, :])
        self.Q = (L / 2) * I @ C
        self.dpsi = P[:, :n_phi]  # phi' basis
        self.psi = (L / 2) * I[:, :n_phi]  # phi basis, psi(0) = 0
        self.chi = P[:, :n_eps]  # eps basis
        self.n_phi, self.n_eps = n_phi, n_eps
        self.n = n_phi + n_eps
        wk = self.w
        self.Kphi = p["EI"] * (self.dpsi.T * wk) @ self.dpsi
        self.Keps = p["EA"] * (self.chi.T * wk) @ self.chi

    def kinematics(self, z, zd, thd):
        """R, G = dR/dz, and c, the acceleration's terms other than G zdd and thetaddot z x R
        (A = G zdd + thetaddot z x R + c), at the Gauss nodes; and rhoA times the weights."""
        p, npi = self.p, self.n_phi
        a, e = z[:npi], z[npi:]
        ad, ed = zd[:npi], zd[npi:]
        phi, phid = self.psi @ a, self.psi @ ad
        eps, epsd = self.chi @ e, self.chi @ ed
        c, s = np.cos(phi), np.sin(phi)
        st = 1 + eps
        # Every nested integral int_0^s in one product with the integration matrix:
        # R, G's columns, and d/dt(G) zd = int [2 eps_t phi_t n - (1 + eps) phi_t^2 t], with
        # t = (c, s) and n = (-s, c).
        cols = np.hstack(
            [
                np.stack(
                    [
                        st * c,
                        st * s,
                        -2 * epsd * phid * s - st * phid**2 * c,
                        2 * epsd * phid * c - st * phid**2 * s,
                    ],
                    axis=1,
                ),
                (-st * s)[:, None] * self.psi,
                (c[:, None] * self.chi),
                (st * c)[:, None] * self.psi,
                (s[:, None] * self.chi),
            ]
        )
        I = self.Q @ cols
        n = self.n
        Rx, Ry = p["l0"] + I[:, 0], I[:, 1]
        gqx, gqy = I[:, 2], I[:, 3]
        Gx, Gy = I[:, 4 : 4 + n], I[:, 4 + n : 4 + 2 * n]
        Rdx, Rdy = Gx @ zd, Gy @ zd
        # z x R = (-Ry, Rx); c = d/dt(G) zd + 2 thetadot z x R_t - thetadot^2 R.
        cx = gqx - 2 * thd * Rdy - thd**2 * Rx
        cy = gqy + 2 * thd * Rdx - thd**2 * Ry
        return Rx, Ry, Gx, Gy, cx, cy, p["rhoA"] * self.w

    def system(self, z, zd, thd):
        """Mass blocks and the forces other than thetaddot's and tau's, for the absolute
        acceleration A = G zdd + thetaddot z x R + c, G = dR/dz."""
        p, npi = self.p, self.n_phi
        a, e = z[:npi], z[npi:]
        ad, ed = zd[:npi], zd[npi:]
        Rx, Ry, Gx, Gy, cx, cy, wr = self.kinematics(z, zd, thd)
        WGx, WGy = wr[:, None] * Gx, wr[:, None] * Gy
        Mbb = Gx.T @ WGx + Gy.T @ WGy
        Mbt = -WGx.T @ Ry + WGy.T @ Rx
        Mtt = wr @ (Rx * Rx + Ry * Ry)
        fint = np.concatenate([self.Kphi @ (a + p["eta"] * ad), self.Keps @ (e + p["eta_a"] * ed)])
        fb = -(WGx.T @ cx + WGy.T @ cy) - fint
        ft = -(wr @ (-Ry * cx + Rx * cy))
        return Mbb, Mbt, Mtt, fb, ft

    def translation_terms(self, z, zd, thd):
        """What a free hub's translation needs of this beam, in its frame: int rhoA G (2 x n),
        int rhoA z x R (2,), int rhoA c (2,) with c of `kinematics`, and the mass int rhoA."""
        Rx, Ry, Gx, Gy, cx, cy, wr = self.kinematics(z, zd, thd)
        G = np.stack([wr @ Gx, wr @ Gy])
        zr = np.array([-(wr @ Ry), wr @ Rx])
        cc = np.array([wr @ cx, wr @ cy])
        return G, zr, cc, wr.sum()

    def tip(self, z):
        a, e = z[: self.n_phi], z[self.n_phi :]
        phi, eps = self.psi @ a, self.chi @ e
        st = 1 + eps
        return self.p["l0"] + self.w @ (st * np.cos(phi)), self.w @ (st * np.sin(phi))


class Progress:
    """Prints the simulated time reached every tenth of the run, to stderr."""

    def __init__(self, label, t_end):
        self.label, self.t_end, self.next, self.t0 = label, t_end, 0.1 * t_end, time.time()

    def __call__(self, t):
        if t >= self.next:
            print(f"  [{self.label}] t = {t:.1f} of {self.t_end:g} s, {time.time() - self.t0:.0f} s", file=sys.stderr, flush=True)
            self.next += 0.1 * self.t_end


def spinup(t, om, ts):
    """Kane's profile: theta, thetadot, thetaddot."""
    if t < ts:
        w = 2 * np.pi / ts
        c = om / ts
        return (
            c * (0.5 * t * t + (np.cos(w * t) - 1) / w**2),
            c * (t - np.sin(w * t) / w),
            c * (1 - np.cos(w * t)),
        )
    return om * (t - ts / 2), om, 0.0


KANE = dict(Ir=1.0, l0=0.0, l=10.0, EI=1.4e4, rhoA=1.2, eta=0.0, EA=2.8e7, eta_a=0.0)
FIG4 = dict(Ir=0.25, l0=0.1, l=1.0, EI=0.045, rhoA=0.2, eta=0.005, EA=1.0e4, eta_a=0.0)
FIG4_LAW = dict(a=1.0, b=21.0, c=0.3, k=0.55, theta0=-np.pi / 3)


def run_kane(n_phi, n_eps, m, rtol):
    b = Beam(KANE, n_phi, n_eps, m)
    n = b.n
    progress = Progress(f"kane {n_phi}/{n_eps}", 20.0)

    def rhs(t, y):
        progress(t)
        z, zd = y[:n], y[n:]
        _, thd, thdd = spinup(t, 6.0, 15.0)
        Mbb, Mbt, _, fb, _ = b.system(z, zd, thd)
        return np.concatenate([zd, np.linalg.solve(Mbb, fb - Mbt * thdd)])

    ts = np.round(np.arange(0, 201) * 0.1, 10)
    # Undamped, so the Ritz model's stiff axial modes oscillate instead of decaying: Radau's
    # Newton iterations then stall, and the explicit DOP853 is about 20 times faster.
    sol = solve_ivp(rhs, (0, 20), np.zeros(2 * n), method="DOP853", t_eval=ts, rtol=rtol, atol=rtol * 1e-3)
    assert sol.success, sol.message
    w = np.array([b.tip(sol.y[:n, i])[1] for i in range(len(ts))])
    return ts, {"tip_deflection": w}


def run_fig4(n_phi, n_eps, m, rtol):
    b = Beam(FIG4, n_phi, n_eps, m)
    n = b.n
    g = FIG4_LAW
    ir = FIG4["Ir"]
    progress = Progress(f"fig4 {n_phi}/{n_eps}", 30.0)

    def rhs(t, y):
        progress(t)
        th, z, thd, zd = y[0], y[1 : n + 1], y[n + 1], y[n + 2 :]
        Mbb, Mbt, Mtt, fb, ft = b.system(z, zd, thd)
        # Eq. 71, tau = -(1/a)[c theta + k thetadot + (b - a) T], with T = tau - I_r thetaddot:
        # b tau = -c theta - k thetadot + (b - a) I_r thetaddot.
        M = np.empty((n + 1, n + 1))
        M[0, 0] = ir + Mtt - (g["b"] - g["a"]) * ir / g["b"]
        M[0, 1:] = Mbt
        M[1:, 0] = Mbt
        M[1:, 1:] = Mbb
        f = np.concatenate([[ft + (-g["c"] * th - g["k"] * thd) / g["b"]], fb])
        acc = np.linalg.solve(M, f)
        return np.concatenate([[thd], zd, acc])

    ts = np.round(np.arange(0, 121) * 0.25, 10)
    y0 = np.zeros(2 * n + 2)
    y0[0] = g["theta0"]
    # Kelvin-Voigt damps the highest Ritz modes at up to eta omega^2, about 2e4 /s here, which
    # bounds DOP853's steps near 2.5e-4 s. Radau IIA, which is not so bounded, was slower
    # still: unfinished after 22 minutes at nphi = 10, rtol = 1e-9 (its Newton iterations and
    # difference Jacobians), where DOP853 takes 9 minutes at nphi = 9, rtol = 1e-10.
    sol = solve_ivp(rhs, (0, 30), y0, method="DOP853", t_eval=ts, rtol=rtol, atol=rtol * 1e-3)
    assert sol.success, sol.message
    tips = np.array([b.tip(sol.y[1 : n + 1, i])[1] for i in range(len(ts))])
    return ts, {"theta": sol.y[0], "tip_deflection": tips}


ARRAY2 = dict(l0=0.1, l=0.6, EI=0.02, rhoA=0.15, eta=0.005, EA=1.0e4, eta_a=0.0)


def run_two(n_phi, n_eps, m, rtol):
    """spacecraft_two_arrays_nonlinear: fig4's beam and ARRAY2 on the pinned hub. On a pinned
    hub a root angle enters no equation: each beam is this model in its own frame, and the
    hub balances I_r thetaddot = tau - T_1 - T_2, each T_i the rate of beam i's angular
    momentum about O."""
    beams = [Beam(FIG4, n_phi, n_eps, m), Beam(ARRAY2, n_phi, n_eps, m)]
    ns = [b.n for b in beams]
    n = sum(ns)
    g = FIG4_LAW
    ir = FIG4["Ir"]
    progress = Progress(f"two {n_phi}/{n_eps}", 30.0)

    def rhs(t, y):
        progress(t)
        th, z, thd, zd = y[0], y[1 : n + 1], y[n + 1], y[n + 2 :]
        M = np.zeros((n + 1, n + 1))
        M[0, 0] = ir - (g["b"] - g["a"]) * ir / g["b"]
        f = np.zeros(n + 1)
        f[0] = (-g["c"] * th - g["k"] * thd) / g["b"]
        o = 0
        for b, nb in zip(beams, ns):
            Mbb, Mbt, Mtt, fb, ft = b.system(z[o : o + nb], zd[o : o + nb], thd)
            M[0, 0] += Mtt
            M[0, 1 + o : 1 + o + nb] = Mbt
            M[1 + o : 1 + o + nb, 0] = Mbt
            M[1 + o : 1 + o + nb, 1 + o : 1 + o + nb] = Mbb
            f[0] += ft
            f[1 + o : 1 + o + nb] = fb
            o += nb
        acc = np.linalg.solve(M, f)
        return np.concatenate([[thd], zd, acc])

    ts = np.round(np.arange(0, 121) * 0.25, 10)
    y0 = np.zeros(2 * n + 2)
    y0[0] = g["theta0"]
    sol = solve_ivp(rhs, (0, 30), y0, method="DOP853", t_eval=ts, rtol=rtol, atol=rtol * 1e-3)
    assert sol.success, sol.message
    out = {"theta": sol.y[0]}
    o = 0
    for i, (b, nb) in enumerate(zip(beams, ns)):
        out[f"tip_deflection_{i + 1}"] = np.array([b.tip(sol.y[1 + o : 1 + o + nb, k])[1] for k in range(len(ts))])
        o += nb
    return ts, out


def rot(a):
    return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])


def run_free(n_phi, n_eps, m, rtol):
    """spacecraft_free: the two arrays on a hub of mass m_h that translates freely, its
    centre of mass at its centre. The hub centre's inertial position X_h is two more
    unknowns; with a_h = Rot(-theta) X_h'' (hub components) beam k's points accelerate by
    A_k + Rot(-phi_k) a_h, and the hub's translation obeys
    m_h a_h + sum_k Rot(phi_k) int rhoA (A_k + Rot(-phi_k) a_h) = 0 (no net external force:
    tau is a pure torque). slewlab instead eliminates the translation through the fixed
    centre of mass; this keeps it as a degree of freedom."""
    beams = [Beam(FIG4, n_phi, n_eps, m), Beam(ARRAY2, n_phi, n_eps, m)]
    angles = [0.0, np.pi]
    ns = [b.n for b in beams]
    n = sum(ns)
    g = FIG4_LAW
    ir, mh = FIG4["Ir"], 2.0
    progress = Progress(f"free {n_phi}/{n_eps}", 30.0)
    N = n + 3  # theta, z, a_h

    def rhs(t, y):
        progress(t)
        th, z, X = y[0], y[1 : n + 1], y[n + 1 : n + 3]
        thd, zd, Xd = y[n + 3], y[n + 4 : 2 * n + 4], y[2 * n + 4 : 2 * n + 6]
        M = np.zeros((N, N))
        f = np.zeros(N)
        M[0, 0] = ir - (g["b"] - g["a"]) * ir / g["b"]
        f[0] = (-g["c"] * th - g["k"] * thd) / g["b"]
        h = slice(n + 1, n + 3)
        M[h, h] = mh * np.eye(2)
        o = 0
        for b, nb, phi in zip(beams, ns, angles):
            Mbb, Mbt, Mtt, fb, ft = b.system(z[o : o + nb], zd[o : o + nb], thd)
            G, zr, cc, mk = b.translation_terms(z[o : o + nb], zd[o : o + nb], thd)
            Rk = rot(phi)  # beam frame -> hub frame; a_k = Rk^T a_h
            r = slice(1 + o, 1 + o + nb)
            M[0, 0] += Mtt
            M[0, r] = Mbt
            M[r, 0] = Mbt
            M[r, r] = Mbb
            f[0] += ft
            f[r] = fb
            # Beam rows: + int rhoA G^T a_k; hub row: + (int rhoA z x R) . a_k.
            M[r, h] += G.T @ Rk.T
            M[0, h] += zr @ Rk.T
            # Translation rows: Rk int rhoA (G zdd + thetaddot z x R + c) + m_k a_h.
            M[h, r] += Rk @ G
            M[h, 0] += Rk @ zr
            M[h, h] += mk * np.eye(2)
            f[h] -= Rk @ cc
            o += nb
        acc = np.linalg.solve(M, f)
        Xdd = rot(th) @ acc[n + 1 : n + 3]
        return np.concatenate([[thd], zd, Xd, [acc[0]], acc[1 : n + 1], Xdd])

    ts = np.round(np.arange(0, 121) * 0.25, 10)
    y0 = np.zeros(2 * n + 6)
    y0[0] = g["theta0"]
    sol = solve_ivp(rhs, (0, 30), y0, method="DOP853", t_eval=ts, rtol=rtol, atol=rtol * 1e-3)
    assert sol.success, sol.message
    out = {"theta": sol.y[0], "hub_x": sol.y[n + 1], "hub_y": sol.y[n + 2]}
    o = 0
    for i, (b, nb) in enumerate(zip(beams, ns)):
        out[f"tip_deflection_{i + 1}"] = np.array([b.tip(sol.y[1 + o : 1 + o + nb, k])[1] for k in range(len(ts))])
        o += nb
    return ts, out


CASES = {
    "free": (run_free, [(5, 3, 28, 1e-9), (7, 4, 36, 1e-9)]),
    "two": (run_two, [(5, 3, 28, 1e-9), (7, 4, 36, 1e-9)]),
    "kane": (run_kane, [(8, 4, 48, 1e-10), (10, 5, 56, 1e-10)]),
    "fig4": (run_fig4, [(7, 4, 36, 1e-10), (9, 5, 44, 1e-10)]),
}


def timed(run, lv):
    t0 = time.time()
    ts, out = run(*lv)
    return ts, out, time.time() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case", choices=CASES)
    ap.add_argument("--toml")
    ap.add_argument("--levels", help="override: nphi,neps,m,rtol;nphi,neps,m,rtol")
    args = ap.parse_args()
    run, levels = CASES[args.case]
    if args.levels:
        levels = [tuple(float(v) if "e" in v else int(v) for v in lv.split(",")) for lv in args.levels.split(";")]
    with Pool(len(levels)) as pool:
        runs = pool.starmap(timed, [(run, lv) for lv in levels])
    results = []
    for lv, (ts, out, secs) in zip(levels, runs):
        results.append(out)
        print(f"nphi = {lv[0]}, neps = {lv[1]}, nodes = {lv[2]}, rtol = {lv[3]:g}: {secs:.1f} s", flush=True)
        for k, v in out.items():
            print(f"  {k}: peak |.| {np.max(np.abs(v)):.12g} (min {v.min():.12g}), end {v[-1]:.12g}")
    for k in results[-1] if len(results) > 1 else []:
        d = np.max(np.abs(results[-1][k] - results[-2][k]))
        print(f"{k}: largest difference between the two levels {d:.3e}")
    if args.toml:
        write_toml(args, levels, ts, results)


def write_toml(args, levels, ts, results):
    fine = results[-1]
    keys = list(fine)
    lv = levels[-1]
    diffs = {k: float(np.max(np.abs(fine[k] - results[-2][k]))) for k in keys}
    with open(args.toml, "w") as f:
        name = {"kane": "spinup_kane", "fig4": "fig4_nonlinear", "two": "spacecraft_two_arrays_nonlinear", "free": "spacecraft_free"}[args.case]
        f.write(f"# Independent reference for scenario {name}\n")
        f.write("# Generated by scripts/ritz_reference.py " + args.case + " (see its docstring): a spectral\n")
        f.write("# Ritz model in strain coordinates (phi' and eps in Legendre polynomials), scipy DOP853.\n")
        f.write(f'source = "scripts/ritz_reference.py {args.case}"\n')
        f.write(f"n_phi = {lv[0]}\nn_eps = {lv[1]}\nnodes = {lv[2]}\nrtol = {lv[3]:g}\n")
        f.write("# Largest difference from the coarser level, a bound on the table's own error.\n")
        f.write("[self_difference]\n")
        for k in keys:
            f.write(f"{k} = {diffs[k]:.3e}\n")
        for i, t in enumerate(ts):
            f.write("\n[[row]]\n")
            f.write(f"t = {float(t)!r}\n")
            for k in keys:
                f.write(f"{k} = {fine[k][i]:.15e}\n")


if __name__ == "__main__":
    sys.exit(main())
