#!/usr/bin/env python3
"""Independent reference for the frequency-domain margins of the constant-gain law, Eq. 71,
on the free hub (a = 1, b = 21, c = 0.3, k = 0.55): the loop broken at the torque input,
its gain crossovers and phase margins, modulus margin, delay margin, gain margins, the
positive-realness of the passive transfers and the loop's high-frequency behaviour.

The plant is the linear hybrid PDE slewlab discretizes (scripts/design_reference.py, whose
functions this imports): hub I_r thetaddot = tau - T, clamped Kelvin-Voigt beam, and
Z(s) = T/theta the root torque per unit hub angle with the hub angle prescribed. Then

    G_theta = theta/tau = 1/(I_r s^2 + Z),    G_T = T/tau = Z G_theta,
    L(s) = (1/a) [(c + k s) G_theta + (b - a) G_T],

so 1 + L = R71 G_theta / a with R71 = c + k s + b Z + a I_r s^2, and 1 + L = 0 exactly at
the closed-loop poles (checked below at the Ritz-24 QZ poles and, Newton-refined, with the
exact Z).

Z two ways, as in design_reference.py:
  * Exact (primary): the Laplace-domain solution of the beam PDE. For |mu l| < 2 the Krylov
    power series of design_reference.z_exact. That series cancels badly for large |mu l|
    (a relative error ~1e-16 e^(0.54 |mu l|): 1.6e-8 at 1e3 rad/s, 1e-2 at 1e4), so for
    |mu l| >= 2 this script solves the same boundary-value problem in the exponential basis
    u = sum_j A_j exp(lambda_j (x - x_j)), lambda_j = i^j mu, each exponential anchored at
    the end where it is largest (x_j = l0 if Re lambda_j <= 0, else the tip), so that every
    basis function is bounded by 1 and the 4 x 4 system for u(l0) = l0, u'(l0) = 1,
    u''(tip) = u'''(tip) = 0 is well conditioned; Z = D (l0 u'''(l0) - u''(l0)).
  * Ritz-24 (check): design_reference.Ritz(24), the Schur complement of its beam block.

Both are checked against the Krylov series summed in 90-digit arithmetic (mpmath) from
1e-2 to 1e5 rad/s: that table is the exact method's own error (<~1e-14 relative).

On s = i omega, omega in [1e-2, 1e3] (log grid of 50001 points, a 4x finer one as a check):
  1. gain crossovers |L| = 1: sign changes of ln|L| on the grid, each refined by Brent's
     root finder in ln omega to ~2e-15 relative; PM = 180 deg + arg L with arg L in
     (-360, 0], i.e. PM = arg(-L) in (-180, 180] (printed with arg L in (-180, 180]);
  2. modulus margin min |1 + L|: every local minimum of the grid refined by Brent's
     minimizer, then polished as the root of d|1 + L|^2/d ln omega = 2 Re(conj(1 + L) s L'),
     L' by the Cauchy integral on a circle of radius 1e-3 |s| (the minimizer alone fixes
     omega only to ~sqrt(eps));
  3. delay margin min PM(rad)/omega_c over the crossovers with PM > 0;
  4. gain margins 1/|L| at the phase crossovers (Im L = 0, Re L < 0), upper where |L| < 1,
     lower where |L| > 1;
  5. the minimum real parts on the grid of s G_theta, Z/s and s G_theta/(a + (b - a) G_T)
     (= (1/b) s/((a/b) I_r s^2 + Z), a hub of inertia a I_r/b on the same beam): all three are
     admittances or impedances of passive systems, so >= 0;
  6. |L| at 1e3, 1e4, 1e5 rad/s: the continuum's L -> 0; a Ritz model's does not (its Z tends
     to s^2 J_res, J_res the part of the beam's inertia its clamped basis cannot reach, so
     L -> (b - a) J_res / (a (I_r + J_res))).

Own error: the exact method's Z against 90-digit arithmetic (table), the refinement
tolerances above, and the same quantities from Ritz-24, whose differences are printed
(Ritz-24's truncation error: ~1e-14 at the crossovers and the modulus margin, whose
frequencies are far below its resolution; 2e-11 in |L| at 1e3 rad/s, 5e-3 at 1e5).
Also checked: 1 + L e^(-s tau) = 0 at the limiting crossover with tau the delay margin,
and there is no phase crossover on [1e3, 1e5] either.

None of slewlab's code is used.

Usage: scripts/loop_reference.py   (needs numpy, scipy and mpmath; a few seconds)
"""
import importlib.util
import json
import os
import sys

import mpmath as mp
import numpy as np
from scipy.optimize import brentq, minimize_scalar

sys.dont_write_bytecode = True  # importing design_reference leaves no __pycache__ behind
_spec = importlib.util.spec_from_file_location(
    "design_reference", os.path.join(os.path.dirname(os.path.abspath(__file__)), "design_reference.py"))
dr = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(dr)

PLANT = dr.PLANT
LAW = dict(a=1.0, b=21.0, c=0.3, k=0.55)
W_LO, W_HI = 1e-2, 1e3
N_GRID = 50001
MU_SWITCH = 2.0  # |mu l| below which the Krylov series is used


# ---------------------------------------------------------------------------------------
# Z(s): exact (series + anchored exponentials), Ritz, and a 90-digit check.

def mu_of(s, p=PLANT):
    D = p["EI"] * (1 + p["eta"] * s)
    return (-p["rhoA"] * s ** 2 / D) ** 0.25, D


def z_expo(s, p=PLANT):
    """Z by the exponential basis, each exponential anchored where it is largest."""
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    L, l0 = p["l"], p["l0"]
    mu, D = mu_of(s, p)
    rot = np.array([1, 1j, -1, -1j])
    lam = mu[:, None] * rot[None, :]
    right = lam.real > 0  # anchored at the tip
    e0 = np.where(right, np.exp(-lam * L), 1.0)  # basis at the root
    eL = np.where(right, 1.0, np.exp(lam * L))  # basis at the tip
    r = rot[None, :]
    A = np.stack([e0, r * e0, r ** 2 * eL, r ** 3 * eL], axis=1)  # rows divided by mu^n
    rhs = np.zeros((len(s), 4), dtype=complex)
    rhs[:, 0] = l0
    rhs[:, 1] = 1 / mu
    co = np.linalg.solve(A, rhs[..., None])[..., 0]
    u2 = mu ** 2 * np.sum(co * r ** 2 * e0, axis=1)
    u3 = mu ** 3 * np.sum(co * r ** 3 * e0, axis=1)
    return D * (l0 * u3 - u2)


def z_exact(s, p=PLANT):
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    out = np.empty_like(s)
    small = np.abs(mu_of(s, p)[0]) * p["l"] < MU_SWITCH
    if small.any():
        out[small] = dr.z_exact(s[small], p)
    if (~small).any():
        out[~small] = z_expo(s[~small], p)
    return out


def z_mp(s, p=PLANT, dps=90):
    """The Krylov series of design_reference.z_exact, summed to convergence in dps digits."""
    with mp.workdps(dps):
        s = mp.mpc(s)
        L, l0 = mp.mpf(p["l"]), mp.mpf(p["l0"])
        D = mp.mpf(p["EI"]) * (1 + mp.mpf(p["eta"]) * s)
        z4 = -mp.mpf(p["rhoA"]) * s ** 2 / D * L ** 4
        S = T = U = V = mp.mpc(0)
        t = mp.mpc(1)
        j = 0
        while True:
            S += t
            T += t / (4 * j + 1)
            U += t / ((4 * j + 1) * (4 * j + 2))
            V += t / ((4 * j + 1) * (4 * j + 2) * (4 * j + 3))
            t = t * z4 / ((4 * j + 1) * (4 * j + 2) * (4 * j + 3) * (4 * j + 4))
            j += 1
            if j > 10 and abs(t) < mp.mpf(10) ** (-dps) * abs(S):
                break
        mu4 = z4 / L ** 4
        Tv, Uv, Vv = L * T, L ** 2 * U, L ** 3 * V
        r1 = -(l0 * mu4 * Uv + mu4 * Vv)
        r2 = -(l0 * mu4 * Tv + mu4 * Uv)
        det = S * S - Tv * mu4 * Vv
        Cc = (r1 * S - Tv * r2) / det
        Ee = (S * r2 - mu4 * Vv * r1) / det
        return complex(D * (l0 * Ee - Cc))


def chunked(f, n=2000):
    def g(s):
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        return np.concatenate([f(s[i:i + n]) for i in range(0, len(s), n)])
    return g


class Plant:
    def __init__(self, name, Z):
        self.name, self.Z = name, Z

    def parts(self, s):
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        z = self.Z(s)
        g = 1 / (PLANT["Ir"] * s ** 2 + z)
        gt = z * g
        a, b, c, k = (LAW[x] for x in "abck")
        return z, g, gt, ((c + k * s) * g + (b - a) * gt) / a

    def L(self, s):
        return self.parts(s)[3]

    def L1(self, x):
        """L(i e^x), scalar."""
        return self.L(np.array([1j * np.exp(x)]))[0]

    def dL(self, s):
        return dr.taylor(self.L, complex(s), 1e-3 * abs(s), 1)[1]


# ---------------------------------------------------------------------------------------
# The margins of one model.

def sign_changes(v):
    return np.where(np.sign(v[:-1]) * np.sign(v[1:]) < 0)[0]


def analyze(pl, n=N_GRID):
    x = np.linspace(np.log(W_LO), np.log(W_HI), n)
    w = np.exp(x)
    s = 1j * w
    z, g, gt, L = pl.parts(s)
    a, b = LAW["a"], LAW["b"]
    out = dict(n=n)
    # 1. gain crossovers
    lm = np.log(np.abs(L))
    xc = [brentq(lambda t: np.log(abs(pl.L1(t))), x[i], x[i + 1], xtol=1e-15, rtol=1e-15, maxiter=200)
          for i in sign_changes(lm)]
    wc = np.exp(xc)
    Lc = np.array([pl.L1(t) for t in xc])
    out["wc"] = wc
    out["absLc"] = np.abs(Lc)
    out["argL"] = np.degrees(np.angle(Lc))  # (-180, 180]
    out["pm"] = np.degrees(np.angle(-Lc))  # 180 + arg L, arg L in (-360, 0] == (-180, 180]
    # 3. delay margin
    pos = out["pm"] > 0
    dm = np.radians(out["pm"][pos]) / wc[pos]
    out["delay"] = dm.min() if len(dm) else np.inf
    out["delay_at"] = wc[pos][np.argmin(dm)] if len(dm) else None
    # 2. modulus margin
    F = np.abs(1 + L)
    loc = [i for i in range(1, n - 1) if F[i] <= F[i - 1] and F[i] <= F[i + 1]]
    mins = []
    for i in loc:
        r = minimize_scalar(lambda t: abs(1 + pl.L1(t)), bounds=(x[i - 1], x[i + 1]), method="bounded",
                            options=dict(xatol=1e-13))
        xb = r.x

        def dF2(t):
            sv = 1j * np.exp(t)
            Fv = 1 + pl.L1(t)
            return 2 * (np.conj(Fv) * sv * pl.dL(sv)).real

        lo_, hi_ = x[i - 1], x[i + 1]
        if dF2(lo_) < 0 < dF2(hi_):
            xp = brentq(dF2, lo_, hi_, xtol=1e-15, rtol=1e-15)
        else:
            xp = xb
        mins.append((abs(1 + pl.L1(xp)), np.exp(xp), abs(1 + pl.L1(xb)), np.exp(xb)))
    mins.sort()
    out["mod_minima"] = mins
    out["mod"], out["mod_w"], out["mod_brent"], out["mod_w_brent"] = mins[0]
    if F[0] < out["mod"] or F[-1] < out["mod"]:
        out["mod_edge_warning"] = True
    # 4. phase crossovers and gain margins
    xp = [brentq(lambda t: pl.L1(t).imag, x[i], x[i + 1], xtol=1e-15, rtol=1e-15)
          for i in sign_changes(L.imag)]
    Lp = np.array([pl.L1(t) for t in xp])
    keep = Lp.real < 0
    out["wp"] = np.exp(np.array(xp))[keep] if len(xp) else np.array([])
    out["Lp"] = Lp[keep] if len(xp) else np.array([])
    gm = 1 / np.abs(out["Lp"])
    out["gm_upper"] = gm[gm > 1].min() if np.any(gm > 1) else np.inf
    out["gm_lower"] = gm[gm < 1].max() if np.any(gm < 1) else None
    ph = np.degrees(np.angle(L))
    out["imL_max"] = L.imag.max()
    out["imL_max_w"] = w[np.argmax(L.imag)]
    out["arg_range"] = (ph.min(), w[np.argmin(ph)], ph.max(), w[np.argmax(ph)])
    # 5. positive realness
    pr = {}
    for key, f in (("s G_theta", s * g), ("Z/s", z / s), ("s G_theta/(a + (b-a) G_T)", s * g / (a + (b - a) * gt))):
        i = np.argmin(f.real)
        j = np.argmin(f.real / np.abs(f))
        pr[key] = (f.real[i], w[i], (f.real / np.abs(f))[j], w[j])
    out["pr"] = pr
    # 6. high frequency
    out["hf"] = {W: abs(pl.L(1j * W)[0]) for W in (1e3, 1e4, 1e5)}
    out["g1"] = pl.parts(1j)[1][0]
    out["gt1"] = pl.parts(1j)[2][0]
    return out


# ---------------------------------------------------------------------------------------

def fmt_list(v, f="{!r}"):
    return "[" + ", ".join(f.format(float(t)) for t in v) + "]"


def newton(pl, s0):
    s = complex(s0)
    for _ in range(30):
        F = 1 + pl.L(s)[0]
        ds = F / pl.dL(s)
        s -= ds
        if abs(ds) < 1e-15 * abs(s):
            break
    return s


def main():
    ex = Plant("exact", z_exact)
    r24m = dr.Ritz(24)
    r16m = dr.Ritz(16)
    rz = Plant("Ritz-24", chunked(r24m.Z))
    a, b, c, k = (LAW[x] for x in "abck")
    Ir = PLANT["Ir"]
    print(f"Eq. 71 on the free hub: a = {a:g}, b = {b:g}, c = {c:g}, k = {k:g}; plant {PLANT}")

    print("\nZ(i omega) against the Krylov series in 90-digit arithmetic (relative errors):")
    print(f"  {'omega':>8s} {'|mu l|':>7s} {'exact (used)':>13s} {'series alone':>13s} {'exponentials':>13s}"
          f" {'Ritz-24':>10s} {'Ritz-16':>10s}")
    worst = 0.0
    for W in (1e-2, 0.1, 1, 4.3, 9, 12, 30, 100, 300, 1e3, 1e4, 1e5):
        sv = 1j * W
        zm = z_mp(sv)
        e = lambda v: abs(complex(v[0]) - zm) / abs(zm)
        worst = max(worst, e(z_exact(sv)))
        print(f"  {W:8g} {abs(mu_of(sv)[0]) * PLANT['l']:7.3f} {e(z_exact(sv)):13.2e} {e(dr.z_exact(sv)):13.2e}"
              f" {e(z_expo(sv)):13.2e} {e(r24m.Z(sv)):10.2e} {e(r16m.Z(sv)):10.2e}")
    print(f"  largest relative error of the exact Z used here: {worst:.1e}")

    # closed-loop poles: 1 + L = 0
    q = (c, k, b)
    ev = r24m.poles(71, q)
    print("\nClosed-loop poles (Ritz-24 QZ, design_reference.Ritz.poles) and 1 + L there:")
    up = [z for z in ev[:12] if z.imag > 0]
    worst24 = max(abs(1 + rz.L(z)[0]) for z in ev[:12])
    for j, p0 in enumerate(up[:3]):
        pe = newton(ex, p0)
        print(f"  QZ pole {p0.real:+.15f} {p0.imag:+.15f}i: |1 + L_Ritz24| = {abs(1 + rz.L(p0)[0]):.2e}, "
              f"|1 + L_exact| = {abs(1 + ex.L(p0)[0]):.2e}")
        print(f"    Newton on the exact 1 + L: s = {pe.real:.17g} {pe.imag:+.17g}i, |1 + L_exact| = "
              f"{abs(1 + ex.L(pe)[0]):.2e} (|L| = {abs(ex.L(pe)[0]):.3f}), |R71|/(b|Z|) = "
              f"{abs(dr.charfun(71, np.array([pe]), q, z_exact)[0]) / (b * abs(z_exact(pe)[0])):.2e}, "
              f"|exact - QZ| = {abs(pe - p0):.1e}" + ("   <- slowest pair" if j == 0 else ""))
    print(f"  max |1 + L_Ritz24| over the 12 rightmost QZ poles: {worst24:.2e}")

    res = {}
    for pl in (ex, rz):
        res[pl.name] = analyze(pl)
    fine = analyze(ex, 4 * (N_GRID - 1) + 1)

    for name, o in res.items():
        print("\n" + "=" * 100 + f"\n{name} Z, grid of {o['n']} points on [{W_LO:g}, {W_HI:g}] rad/s")
        print(f"  G_theta(i)  = {complex(o['g1'])!r}")
        print(f"  G_T(i)      = {complex(o['gt1'])!r}")
        print(f"  gain crossovers ({len(o['wc'])}):")
        for wv, al, ag, pm in zip(o["wc"], o["absLc"], o["argL"], o["pm"]):
            print(f"    omega_c = {float(wv)!r} rad/s  (|L| - 1 = {al - 1:+.1e}), arg L = {ag:+.12f} deg, PM = {pm:+.12f} deg")
        print(f"  delay margin: {float(o['delay'])!r} s (at omega_c = {float(o['delay_at'])!r})")
        print(f"  modulus margin: min |1 + L| = {float(o['mod'])!r} at omega = {float(o['mod_w'])!r} rad/s")
        print(f"    (Brent's minimizer alone: {float(o['mod_brent'])!r} at {float(o['mod_w_brent'])!r}); other local minima: "
              + ", ".join(f"{m[0]:.6f} at {m[1]:.6f}" for m in o["mod_minima"][1:6]))
        if o.get("mod_edge_warning"):
            print("    WARNING: |1 + L| at an end of the range is below the interior minimum")
        if len(o["wp"]):
            for wv, Lv in zip(o["wp"], o["Lp"]):
                print(f"  phase crossover at {float(wv)!r} rad/s: L = {complex(Lv)!r}, 1/|L| = {float(1 / abs(Lv))!r}")
        else:
            print(f"  no phase crossover: Im L < 0 on the whole grid (max Im L = {o['imL_max']:.3e} at "
                  f"{o['imL_max_w']:.4g} rad/s); arg L in [{o['arg_range'][0]:.6f}, {o['arg_range'][2]:.6f}] deg "
                  f"(min at {o['arg_range'][1]:.4g}, max at {o['arg_range'][3]:.4g} rad/s)")
        print(f"  gain margins: upper {float(o['gm_upper'])!r}, lower "
              f"{'none' if o['gm_lower'] is None else repr(float(o['gm_lower']))}")
        print("  positive realness on the grid (min Re, at omega; min Re/|.|, at omega):")
        for key, (mr, wr, mc, wcos) in o["pr"].items():
            print(f"    {key:28s} min Re = {mr:+.6e} at {wr:.6g}; min cos(arg) = {mc:+.6e} at {wcos:.6g}"
                  f"  -> {'positive real' if mr >= 0 else 'NOT positive real'}")
        print("  |L| at high frequency: " + ", ".join(f"{W:g}: {v:.6e}" for W, v in o["hf"].items()))

    # the continuum's and Ritz-24's tails
    e, r = res["exact"], res["Ritz-24"]
    sl = np.log(e["hf"][1e5] / e["hf"][1e4]) / np.log(10)
    jres = r24m.J - r24m.mv @ np.linalg.solve(r24m.mb, r24m.mv)
    print(f"\nHigh frequency: exact |L| falls like omega^{sl:.3f} between 1e4 and 1e5 rad/s; beyond Ritz-24's "
          f"resolution its Z -> s^2 J_res, J_res = {jres:.6e} kg m^2, so |L| -> (b - a) J_res/(a (I_r + J_res)) = "
          f"{(b - a) * jres / (a * (Ir + jres)):.6e} (Ritz-24 |L(1e7 i)| = {abs(rz.L(1e7j)[0]):.6e})")

    wh = np.geomspace(W_HI, 1e5, 20001)
    Lh = ex.L(1j * wh)
    print(f"  above the range, exact on [1e3, 1e5] rad/s: max Im L = {Lh.imag.max():.3e}, arg L in "
          f"[{np.degrees(np.angle(Lh)).min():.4f}, {np.degrees(np.angle(Lh)).max():.4f}] deg, max |L| = "
          f"{np.abs(Lh).max():.4e}")
    tau = e["delay"]
    wd = e["delay_at"]
    print(f"\nDelay check: with L e^(-s tau), tau = the delay margin, |1 + L(i w_c) e^(-i w_c tau)| = "
          f"{abs(1 + ex.L(1j * wd)[0] * np.exp(-1j * wd * tau)):.1e} at the limiting crossover")

    # grid check
    same = len(fine["wc"]) == len(e["wc"])
    dwc = np.max(np.abs(fine["wc"] / e["wc"] - 1)) if same else np.nan
    print(f"\nGrid check (exact, {fine['n']} points): {len(fine['wc'])} crossovers (vs {len(e['wc'])}), "
          f"max relative change {dwc:.1e}; modulus margin change {abs(fine['mod'] - e['mod']):.1e} at a frequency "
          f"changed by {abs(fine['mod_w'] / e['mod_w'] - 1):.1e}; {len(fine['wp'])} phase crossovers")

    # differences
    print("\n" + "=" * 100 + "\nDifferences exact - Ritz-24:")
    if len(r["wc"]) == len(e["wc"]):
        print(f"  gain crossovers (relative): {fmt_list(r['wc'] / e['wc'] - 1, '{:+.2e}')}")
        print(f"  phase margins (deg):        {fmt_list(r['pm'] - e['pm'], '{:+.2e}')}")
    else:
        print(f"  DIFFERENT NUMBER OF CROSSOVERS: exact {len(e['wc'])}, Ritz-24 {len(r['wc'])}")
    print(f"  delay margin (relative):    {r['delay'] / e['delay'] - 1:+.2e}")
    print(f"  modulus margin:             {r['mod'] - e['mod']:+.2e}; its frequency (relative) "
          f"{r['mod_w'] / e['mod_w'] - 1:+.2e}")
    print(f"  phase crossovers:           exact {len(e['wp'])}, Ritz-24 {len(r['wp'])}")
    print(f"  G_theta(i) (relative):      {abs(r['g1'] - e['g1']) / abs(e['g1']):.2e}")
    print(f"  G_T(i) (relative):          {abs(r['gt1'] - e['gt1']) / abs(e['gt1']):.2e}")
    for key in e["pr"]:
        print(f"  min Re {key:28s} {r['pr'][key][0] - e['pr'][key][0]:+.2e} (relative "
              f"{(r['pr'][key][0] - e['pr'][key][0]) / abs(e['pr'][key][0]):+.1e})")
    for W in e["hf"]:
        print(f"  |L| at {W:g} rad/s (relative):  {r['hf'][W] / e['hf'][W] - 1:+.2e}")

    table = dict(
        arg_convention="PM = 180 deg + arg L(i omega_c), arg L in (-360, 0] deg, i.e. PM = arg(-L) in (-180, 180]",
        gain_crossovers_rad_s=[float(v) for v in e["wc"]],
        phase_margins_deg=[float(v) for v in e["pm"]],
        arg_L_at_crossovers_deg=[float(v) for v in e["argL"]],
        modulus_margin=float(e["mod"]),
        modulus_margin_omega_rad_s=float(e["mod_w"]),
        delay_margin_s=float(e["delay"]),
        delay_margin_omega_c_rad_s=float(e["delay_at"]),
        phase_crossovers_rad_s=[float(v) for v in e["wp"]],
        gain_margins=dict(upper=float(e["gm_upper"]), lower=e["gm_lower"]),
        min_re_s_G_theta=float(e["pr"]["s G_theta"][0]),
        min_re_Z_over_s=float(e["pr"]["Z/s"][0]),
        min_re_s_G_theta_over_a_plus_bma_G_T=float(e["pr"]["s G_theta/(a + (b-a) G_T)"][0]),
        abs_L_high_frequency={f"{W:g}": float(v) for W, v in e["hf"].items()},
        G_theta_at_1=[float(e["g1"].real), float(e["g1"].imag)],
        G_T_at_1=[float(e["gt1"].real), float(e["gt1"].imag)],
    )
    print("\n" + "=" * 100 + "\nREFERENCE (exact Z):")
    print(json.dumps(table, indent=1))


if __name__ == "__main__":
    main()
