#!/usr/bin/env python3
"""Close Eq. 71 on slewlab's exported FE model with python-control, and compare the poles
with `slewlab modes`: the continuous closed loop, and the sampled one (ZOH, T at t_k-).

    pip install control h5py
    slewlab export-ss data/scenarios/fig4_pd.toml --elements 16 --out fig4_ss.h5
    python3 examples/export_to_python_control.py fig4_ss.h5 data/scenarios/fig4_pd.toml \\
        --elements 16 [--slewlab target/release/slewlab] [--sample-period 0.02]

The file holds the open loop (ss/A, ss/B, ss/C, ss/D; input tau, outputs theta, thetadot,
S0, M0, tip deflection) and the law's blocks (law/A, law/B, law/C, law/D over
y = (theta, thetadot, T), T = l0 S0 - M0).

D is nonzero for the FE model: the root element's consistent mass makes S0 and M0 jump with
tau (O(h); the continuum's D is 0). In continuous time python-control's feedback() solves
that algebraic loop. A sampled controller reads T at t_k-, with the previous torque still
applied, so for the sampled poles D is applied to the previous sample's torque: the state is
augmented with tau_{k-1}. python-control's c2d model would feed D the current torque, the
t_k+ convention, whose limit converges only at O(h).
"""
import argparse
import json
import subprocess
import sys

import control
import h5py
import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file", help="an HDF5 file written by `slewlab export-ss`")
    ap.add_argument("scenario", help="the scenario it was exported from")
    ap.add_argument("--elements", type=int, help="as given to export-ss")
    ap.add_argument("--slewlab", default="slewlab", help="the slewlab binary")
    ap.add_argument("--sample-period", type=float, default=0.02)
    ap.add_argument("--count", type=int, default=8, help="poles compared")
    a = ap.parse_args()

    f = h5py.File(a.file, "r")
    A, B, C, D = (f["ss/" + k][()] for k in "ABCD")
    l0 = float(f.attrs["l0"])
    la, lb, lc, ld = (f["law/" + k][()] for k in "ABCD")
    # The law's inputs: theta, thetadot and T = l0 S0 - M0.
    sel = np.array([[1, 0, 0, 0, 0], [0, 1, 0, 0, 0], [0, 0, l0, -1, 0]], dtype=float)
    plant = control.ss(A, B, sel @ C, sel @ D)
    if la.shape[0] > 0:
        law = control.ss(la, lb, lc, ld)
    else:
        law = control.ss([], [], [], ld)
    # tau = law(y): positive feedback of the law's output into the plant's input.
    closed = control.feedback(plant, law, sign=+1)
    poles = control.poles(closed)

    cmd = [a.slewlab, "modes", a.scenario, "--json", "--count", str(a.count)]
    if a.elements:
        cmd += ["--elements", str(a.elements)]
    ref = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    worst = 0.0
    print("continuous closed-loop poles: slewlab modes | python-control | rel. diff")
    for re, im in ref["closed_loop_poles"][: a.count]:
        s = complex(re, im)
        p = poles[np.argmin(np.abs(poles - s))]
        rel = abs(p - s) / abs(s)
        worst = max(worst, rel)
        print(f"  {s.real:+.12e} {s.imag:+.12e}i | {p.real:+.12e} {p.imag:+.12e}i | {rel:.2e}")
    print(f"largest relative difference {worst:.2e}")

    # Sampled: x_{k+1} = Ad x_k + Bd tau_k, y_k = C x_k + D tau_{k-1} (T at t_k-).
    ts = a.sample_period
    dp = control.c2d(plant, ts, method="zoh")
    Ad, Bd, Cd, Dd = (np.asarray(m) for m in (dp.A, dp.B, dp.C, dp.D))
    if la.shape[0] > 0:
        raise SystemExit("the sampled comparison here handles static laws (Eq. 71) only")
    K = np.asarray(ld).reshape(1, 3)
    n = Ad.shape[0]
    F = np.zeros((n + 1, n + 1))
    # tau_k = K (Cd x_k + Dd tau_{k-1})
    kx, kt = K @ Cd, (K @ Dd).item()
    F[:n, :n] = Ad + Bd @ kx
    F[:n, n] = (Bd * kt).ravel()
    F[n, :n] = kx
    F[n, n] = kt
    z = np.linalg.eigvals(F)
    z = z[np.argsort(-np.abs(z), kind="stable")]
    cmd = [a.slewlab, "modes", a.scenario, "--json", "--sample-period", str(ts)]
    if a.elements:
        cmd += ["--elements", str(a.elements)]
    sref = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    zs = [complex(*p) for p in sref["sampled_poles"]][: a.count]
    worst_z = max(abs(z[np.argmin(np.abs(z - w))] - w) for w in zs)
    print(f"sampled poles at Ts = {ts} s: spectral radius {np.abs(z).max():.12f} "
          f"(slewlab {sref['sampled_spectral_radius']:.12f}); largest |difference| of the "
          f"{len(zs)} largest: {worst_z:.2e}")
    return 0 if worst < 1e-8 and worst_z < 1e-6 else 1


if __name__ == "__main__":
    sys.exit(main())
