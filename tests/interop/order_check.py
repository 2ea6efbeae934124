#!/usr/bin/env python3
"""Checks gearbox_monitor's computed order tracking against numpy least squares.

Usage: order_check.py OUTDIR   (written by examples/order_track.rs, see tests/interop/order.sh)

Per block of OUTDIR/orders.csv, numpy fits the raw samples of OUTDIR/signal.csv in [start, end)
onto cos kθ(t), sin kθ(t) of every order at once, θ(t) from the keyphasor pulses by its own
interpolation: a cubic numpy.polyfit of θ = 2πk against the pulse times over the block and one
revolution either side (exact for the constant-acceleration run-up, and not our scheme). Two fits:
- unweighted: an estimator independent of ours. Ours (a Hann-windowed DFT in the angle domain)
  weighs the samples differently, so the two differ by noise: √(1.5 − 1) = 0.71 of the
  least-squares scatter (the Cramér–Rao bound σ/A·√(2/M)), computed per block below; the bound is
  4.7 times that, 0.8 % at the 46X;
- Hann-weighted in angle: the same weighting as ours, so the two agree to the resampling
  (weights uniform in angle vs in time, 0.3 % apart within a block): measured 1.5e-5 and
  0.0002°, bounds 1e-4 and 0.005°.
Both fits and ours must be within 1 % (amplitude) and 2° (phase) of OUTDIR/truth.csv.
"""
import pathlib
import sys

import numpy as np


def load(path):
    return np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def fit(t, x, theta, orders, weights):
    """Weighted least squares of x onto cos/sin(k θ): amplitude and phase per order."""
    cols = []
    for k in orders:
        cols += [np.cos(k * theta), np.sin(k * theta)]
    a = np.column_stack(cols)
    sw = np.sqrt(weights)
    c, *_ = np.linalg.lstsq(a * sw[:, None], x * sw, rcond=None)
    c, s = c[0::2], c[1::2]
    # x = c·cos + s·sin = A·cos(kθ + φ): A = √(c² + s²), φ = atan2(−s, c).
    return np.hypot(c, s), np.arctan2(-s, c)


def wrap(d):
    return (d + np.pi) % (2 * np.pi) - np.pi


def main():
    out = pathlib.Path(sys.argv[1])
    sig = load(out / "signal.csv")
    t_all, x_all = sig[:, 0], sig[:, 1]
    fs = 1.0 / np.median(np.diff(t_all[:1000]))
    pulses = load(out / "pulses.csv")[:, 0]
    truth = load(out / "truth.csv")
    orders = truth[:, 0]
    est = load(out / "orders.csv")
    blocks = sorted(set(map(tuple, est[:, 0:2])))
    # The noise σ of a block: the residual of its unweighted fit.
    worst = {"ls": 0.0, "ls_z": 0.0, "hann": 0.0, "hann_phase": 0.0, "ours_truth": 0.0,
             "ls_truth": 0.0, "phase_truth": 0.0}
    for start, end in blocks:
        rows = est[(est[:, 0] == start) & (est[:, 1] == end)]
        ours = {r[4]: (r[5], r[6]) for r in rows}
        sel = (t_all >= start) & (t_all < end)
        t, x = t_all[sel], x_all[sel]
        period = (end - start) / 128
        near = (pulses >= start - 1.5 * period) & (pulses <= end + 1.5 * period)
        k = np.nonzero(near)[0].astype(float)
        tc, ts = 0.5 * (start + end), end - start
        poly = np.polyfit((pulses[near] - tc) / ts, 2 * np.pi * k, 3)
        theta = np.polyval(poly, (t - tc) / ts)
        amp, ph = fit(t, x, theta, orders, np.ones_like(t))
        resid = x - sum(a * np.cos(o * theta + p) for o, a, p in zip(orders, amp, ph))
        sigma = resid.std()
        th0 = np.polyval(poly, (start - tc) / ts)
        revs = np.round((np.polyval(poly, (end - tc) / ts) - th0) / (2 * np.pi))
        hann = 0.5 - 0.5 * np.cos((theta - th0) / revs)
        amp_h, ph_h = fit(t, x, theta, orders, hann)
        for i, o in enumerate(orders):
            a_ours, p_ours = ours[o]
            d = abs(a_ours / amp[i] - 1)
            bound = sigma / truth[i, 1] * np.sqrt(2 / len(t))
            worst["ls"] = max(worst["ls"], d)
            worst["ls_z"] = max(worst["ls_z"], d / (np.sqrt(0.5) * bound))
            worst["hann"] = max(worst["hann"], abs(a_ours / amp_h[i] - 1))
            worst["hann_phase"] = max(worst["hann_phase"], abs(np.degrees(wrap(p_ours - ph_h[i]))))
            worst["ours_truth"] = max(worst["ours_truth"], abs(a_ours / truth[i, 1] - 1))
            worst["ls_truth"] = max(worst["ls_truth"], abs(amp[i] / truth[i, 1] - 1),
                                    abs(amp_h[i] / truth[i, 1] - 1))
            worst["phase_truth"] = max(worst["phase_truth"],
                                       abs(np.degrees(wrap(p_ours - truth[i, 2]))),
                                       abs(np.degrees(wrap(ph[i] - truth[i, 2]))))
    print(f"order_check: {len(blocks)} blocks × {len(orders)} orders, {len(t_all)} samples at {fs:.0f} Hz")
    print(f"  ours vs numpy least squares (unweighted): worst {worst['ls']:.2e} "
          f"({worst['ls_z']:.1f} σ of the expected difference; bound 0.8 %)")
    print(f"  ours vs numpy least squares (Hann in angle): worst {worst['hann']:.2e}, "
          f"phase {worst['hann_phase']:.4f}° (bounds 1e-4, 0.005°)")
    print(f"  against the truth: ours {worst['ours_truth']:.2e}, numpy {worst['ls_truth']:.2e} "
          f"(bound 1 %); phase {worst['phase_truth']:.3f}° (bound 2°)")
    ok = (worst["ls"] < 0.008 and worst["hann"] < 1e-4 and worst["hann_phase"] < 0.005
          and worst["ours_truth"] < 0.01 and worst["ls_truth"] < 0.01 and worst["phase_truth"] < 2.0)
    print("order_check:", "ok" if ok else "FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
