#!/usr/bin/env python3
"""Load a slewlab run file with h5py and plot the paper's four panels with matplotlib.

    pip install h5py matplotlib
    python3 examples/read_results.py slewlab-fig4_pd.h5 [--out PNG]

The layout is documented in docs/hdf5-layout.md. This script reads what it draws from the file
(names, units and the law's description), so it works for every law.
"""
import argparse
import sys

import h5py
import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt  # noqa: E402


def text(attrs, key, default=""):
    v = attrs.get(key, default)
    return v.decode() if isinstance(v, bytes) else str(v)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file", help="an HDF5 file written by `slewlab run`")
    ap.add_argument("--out", help="PNG to write [default: FILE without .h5, plus _py.png]")
    a = ap.parse_args()

    with h5py.File(a.file, "r") as f:
        if text(f.attrs, "software") != "slewlab" or "hub/theta" not in f:
            sys.exit(f"{a.file} is not a slewlab run file (see docs/hdf5-layout.md)")
        status = text(f.attrs, "status")
        if status != "complete":
            print(f"note: status is {status!r}: {text(f.attrs, 'status_reason')}")
        t = f["time"][:]
        panels = [
            ("hub/theta", "controller/theta_ref", "theta_r (prefilter)"),
            ("hub/theta_dot", "controller/theta_dot_estimate", "observer estimate"),
            ("beam/root_moment", None, None),
            ("hub/torque", None, None),
        ]
        fig, axes = plt.subplots(2, 2, figsize=(14, 9), sharex=True)
        for ax, (path, extra, extra_label) in zip(axes.flat, panels):
            ds = f[path]
            ax.plot(t, ds[:], label=text(ds.attrs, "description", path))
            if extra and extra in f:
                ax.plot(t, f[extra][:], "--", label=extra_label)
            ax.set_ylabel(f"{path.split('/')[-1]} ({text(ds.attrs, 'units')})")
            ax.grid(alpha=0.3)
            ax.legend(loc="upper right", fontsize=8)
        for ax in axes[-1]:
            ax.set_xlabel("t (s)")
        lyap = f["lyapunov"]
        fig.suptitle(
            f"{text(f.attrs, 'law')}\n"
            f"{text(lyap.attrs, 'kind')}: {float(lyap.attrs['M0']):.4g} J -> {lyap['M'][-1]:.4g} J, "
            f"{int(lyap.attrs['violations'])} step(s) increased it; "
            f"N = {int(f.attrs['elements'])}, dt = {float(f.attrs['dt'])} s"
        )
    out = a.out or a.file.removesuffix(".h5") + "_py.png"
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
