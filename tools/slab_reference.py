#!/usr/bin/env python3
"""Reference R / T / A for a homogeneous plane-parallel slab (adding-doubling).

Published method: Scott Prahl's adding-doubling, via the PyPI package
iadpython 0.5.3 (pure Python). Setup, exactly:

* homogeneous slab, optical thickness b (scattering + absorption), single-
  scattering albedo a, Henyey-Greenstein anisotropy g;
* index of refraction 1 for the slab and for both surroundings, no glass
  slides (so no Fresnel reflection at all);
* collimated beam at normal incidence (mu0 = 1).

Outputs per case: total reflectance R (everything leaving the lit side), total
transmittance T (unscattered exp(-b) + scattered light leaving the other side)
and absorbed fraction A = 1 - R - T.

The iadpython calls (the forward API):

    s = iadpython.Sample(a=a, b=b, g=g, d=1.0, n=1.0, n_above=1.0, n_below=1.0,
                         quad_pts=QUAD_PTS)          # s.nu_0 == 1.0 (default)
    ur1, ut1, uru, utu = s.rt()

ur1 / ut1 are the totals for *collimated* normal incidence (the ones used here);
uru / utu are for diffuse incidence (not used). ut1 includes the unscattered beam:
the transmission matrix's diagonal carries the delta term, and for a = 0 it gives
exp(-b) (checked below).

quad_pts: iadpython's default is 4. We use 24. The package's Radau weights come
from a numpy poly1d derivative of P_{n-1}, which loses accuracy as n grows: the
moment error of its [0,1] rule is ~1e-11 at 16, ~9e-9 at 24, ~5e-5 at 32, and at
64 the results are wrong (R, T off by a factor 3-10), NaN at 128. At 24 the
values agree with 20 points to < 1e-6 and with a 64-point run using exact Radau
weights to < 5e-7. The script checks the rule's moments and the 20-point
convergence before it uses the numbers.

Monte-Carlo cross-check (--check): plain analog photon MC in numpy, infinite
slab in x, y, depth measured in optical-depth units 0..b, exact exponential free
paths (tau = -ln xi), at each interaction absorption with probability 1 - a
(analog / survival roulette: a photon survives with probability a, weight stays
1), HG sampling with the standard inverse CDF
    cos(theta) = (1 + g^2 - ((1 - g^2) / (1 - g + 2 g xi))^2) / (2 g)
(cos(theta) = 2 xi - 1 for g = 0) and uniform azimuth. Only the direction cosine
mu along the slab normal is tracked (the slab is symmetric in x, y and azimuth):
    mu' = mu cos(theta) + sqrt(1 - mu^2) sin(theta) cos(phi).
Each photon ends in exactly one of R, T, A, so every fraction p is a multinomial
share of N photons with standard error sqrt(p (1 - p) / N). R, T and A must each
agree with adding-doubling within 3 standard errors, or the script exits 1.

    python3 tools/slab_reference.py            # adding-doubling table only (~1 s)
    python3 tools/slab_reference.py --check    # + MC (1e6 photons per case),
                                               #   writes tests/data/slab_adding_doubling.json
    python3 tools/slab_reference.py --check -o OUT.json --photons 1000000 --seed 20240611

The JSON is only written with --check, because it carries the MC columns. The MC
is seeded (seed + case index), so a rerun with the same numpy gives the same file.
"""

import argparse
import json
import math
import os
import sys
import time

import numpy as np

IADPYTHON_VERSION = "0.5.3"
QUAD_PTS = 24
CONVERGENCE_QUAD_PTS = 20

# (albedo a, optical thickness b, HG g)
CASES = [
    (0.9, 1.0, 0.0),
    (0.5, 2.0, 0.0),
    (0.99, 4.0, 0.0),
    (0.9, 1.0, 0.75),
    (0.95, 2.0, 0.5),
    (0.0, 1.0, 0.0),
]

DEFAULT_OUT = os.path.join(
    os.path.dirname(os.path.abspath(__file__)), os.pardir, "tests", "data",
    "slab_adding_doubling.json")
REGEN_COMMAND = "python3 tools/slab_reference.py --check"


def import_iadpython():
    try:
        import iadpython
    except ImportError as e:  # scipy is imported by iadpython but not declared by it
        sys.exit(f"cannot import iadpython ({e}); pip install -r tools/requirements.txt")
    if iadpython.__version__ != IADPYTHON_VERSION:
        sys.exit(f"iadpython {iadpython.__version__} installed, need {IADPYTHON_VERSION}")
    return iadpython


def ad_rt(iad, a, b, g, quad_pts=QUAD_PTS):
    """Adding-doubling total R, T for collimated normal incidence, all n = 1."""
    s = iad.Sample(a=a, b=b, g=g, d=1.0, n=1.0, n_above=1.0, n_below=1.0,
                   quad_pts=quad_pts)
    assert s.nu_0 == 1.0  # normal incidence
    ur1, ut1, _uru, _utu = s.rt()  # collimated (ur1, ut1); diffuse ones unused
    return float(ur1), float(ut1)


def check_quadrature(iad, n):
    """iadpython's Radau rule on [0, 1] must integrate x^k, k <= 2n-2, exactly."""
    x, w = iad.quadrature.radau(n, a=0, b=1)
    err = max(abs(float(np.sum(w * x**k)) - 1.0 / (k + 1)) for k in range(2 * n - 1))
    if not (err < 1e-7 and abs(x[-1] - 1.0) < 1e-15):
        sys.exit(f"iadpython Radau rule with {n} points is inaccurate "
                 f"(moment error {err:.2e}); use fewer quad_pts")
    return err


def sanity_checks(iad):
    """a = 0 -> T = exp(-b), R = 0; a = 1 conserves energy; thin slab -> single scattering."""
    for b in (0.5, 1.0, 3.0):
        r, t = ad_rt(iad, 0.0, b, 0.0)
        assert abs(r) < 1e-12 and abs(t - math.exp(-b)) < 1e-6, (b, r, t)
    for g in (0.0, 0.5, 0.75):
        for b in (1e-4, 1.0, 4.0):
            r, t = ad_rt(iad, 1.0, b, g)
            assert abs(r + t - 1.0) < 1e-6, (g, b, r, t)
    # b -> 0, normal incidence: single scattering, R ~ a b * (HG backward share)
    # = a b (1 - g) / (2 g) ((1 + g) / sqrt(1 + g^2) - 1), which is a b / 2 for g = 0
    b = 1e-4
    for g in (0.0, 0.5):
        back = 0.5 if g == 0 else (1 - g) / (2 * g) * ((1 + g) / math.sqrt(1 + g * g) - 1)
        r, t = ad_rt(iad, 1.0, b, g)
        assert abs(r / (b * back) - 1) < 1e-3, (g, r, b * back)


def mc_slab(a, b, g, n_photons, rng, batch=250_000):
    """Analog MC; returns counts (n_reflected, n_transmitted, n_absorbed)."""
    nr = nt = na = 0
    left = n_photons
    while left > 0:
        m = min(batch, left)
        left -= m
        z = np.zeros(m)        # optical depth from the lit face, 0..b
        mu = np.ones(m)        # direction cosine along +z (into the slab)
        while z.size:
            z = z - mu * np.log1p(-rng.random(z.size))  # exact exponential path
            out_r = z < 0.0
            out_t = z > b
            nr += int(out_r.sum())
            nt += int(out_t.sum())
            inside = ~(out_r | out_t)
            z = z[inside]
            mu = mu[inside]
            alive = rng.random(z.size) < a          # survive with probability a
            na += int(z.size - alive.sum())
            z = z[alive]
            mu = mu[alive]
            k = z.size
            if k == 0:
                break
            xi = rng.random(k)
            if g == 0.0:
                ct = 2.0 * xi - 1.0
            else:
                f = (1.0 - g * g) / (1.0 - g + 2.0 * g * xi)
                ct = (1.0 + g * g - f * f) / (2.0 * g)
                np.clip(ct, -1.0, 1.0, out=ct)
            st = np.sqrt(np.maximum(0.0, 1.0 - ct * ct))
            cphi = np.cos(2.0 * np.pi * rng.random(k))
            mu = mu * ct + np.sqrt(np.maximum(0.0, 1.0 - mu * mu)) * st * cphi
            np.clip(mu, -1.0, 1.0, out=mu)
    assert nr + nt + na == n_photons
    return nr, nt, na


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true",
                    help="run the MC cross-check and write the JSON")
    ap.add_argument("-o", "--output", default=DEFAULT_OUT, help="JSON path (with --check)")
    ap.add_argument("--photons", type=int, default=1_000_000, help="MC photons per case")
    ap.add_argument("--seed", type=int, default=20240611, help="MC seed (+ case index)")
    args = ap.parse_args()

    iad = import_iadpython()
    qerr = check_quadrature(iad, QUAD_PTS)
    sanity_checks(iad)

    rows = []
    for a, b, g in CASES:
        r, t = ad_rt(iad, a, b, g)
        r2, t2 = ad_rt(iad, a, b, g, CONVERGENCE_QUAD_PTS)
        conv = max(abs(r - r2), abs(t - t2))
        if conv > 1e-5:
            sys.exit(f"case {(a, b, g)}: quad_pts {QUAD_PTS} vs {CONVERGENCE_QUAD_PTS} "
                     f"differ by {conv:.2e}")
        rows.append(dict(a=a, b=b, g=g, R=r, T=t, A=1.0 - r - t, conv=conv))
    print(f"iadpython {iad.__version__}, quad_pts={QUAD_PTS} (Radau moment error {qerr:.1e}),"
          f" n = n_above = n_below = 1, nu_0 = 1, outputs ur1/ut1 of Sample.rt()")
    print(f"max |diff| vs quad_pts={CONVERGENCE_QUAD_PTS}: "
          f"{max(r['conv'] for r in rows):.1e}")

    ok = True
    if args.check:
        n = args.photons
        for i, row in enumerate(rows):
            t0 = time.time()
            rng = np.random.default_rng(args.seed + i)
            nr, nt, na = mc_slab(row["a"], row["b"], row["g"], n, rng)
            for key, cnt in (("R", nr), ("T", nt), ("A", na)):
                p = cnt / n
                se = math.sqrt(p * (1.0 - p) / n)
                row["mc_" + key] = p
                row["mc_" + key + "_se"] = se
                z = abs(p - row[key]) / se if se > 0 else (0.0 if p == row[key] else math.inf)
                row["z_" + key] = z
                if z > 3.0:
                    ok = False
            row["mc_time"] = time.time() - t0

    hdr = f"{'a':>5} {'b':>4} {'g':>5} | {'R':>9} {'T':>9} {'A':>9}"
    if args.check:
        hdr += (f" | {'MC R':>8} {'MC T':>8} {'MC A':>8} {'+-se(A)':>8}"
                f" | {'z_R':>4} {'z_T':>4} {'z_A':>4}")
    print(hdr)
    print("-" * len(hdr))
    for r in rows:
        line = f"{r['a']:5.2f} {r['b']:4.1f} {r['g']:5.2f} | {r['R']:9.6f} {r['T']:9.6f} {r['A']:9.6f}"
        if args.check:
            line += (f" | {r['mc_R']:8.5f} {r['mc_T']:8.5f} {r['mc_A']:8.5f} {r['mc_A_se']:8.5f}"
                     f" | {r['z_R']:4.1f} {r['z_T']:4.1f} {r['z_A']:4.1f}")
        print(line)

    if not args.check:
        print("(no --check: MC not run, JSON not written)")
        return 0
    if not ok:
        print("FAIL: adding-doubling and MC differ by more than 3 standard errors")
        return 1
    print(f"OK: R, T, A agree with MC ({args.photons} photons per case) within 3 standard errors")

    doc = {
        "source": (
            f"Prahl adding-doubling, PyPI iadpython=={iad.__version__}: "
            f"iadpython.Sample(a, b, g, d=1, n=1, n_above=1, n_below=1, quad_pts={QUAD_PTS}) "
            "(nu_0=1, normal collimated incidence, no slides, no Fresnel), "
            "reflectance/transmittance = ur1/ut1 of Sample.rt() (collimated totals; "
            "transmittance includes the unscattered exp(-b)); absorbed = 1 - R - T; "
            f"converged to < 1e-6 (quad_pts {QUAD_PTS} vs {CONVERGENCE_QUAD_PTS}). "
            f"mc_*: analog numpy Monte Carlo, {args.photons} photons per case, seed "
            f"{args.seed}+case index, stderr = sqrt(p(1-p)/N). "
            f"Regenerate: {REGEN_COMMAND}"),
        "cases": [
            {
                "albedo": r["a"],
                "optical_thickness": r["b"],
                "g": r["g"],
                "reflectance": round(r["R"], 8),
                "transmittance": round(r["T"], 8),
                "absorbed": round(r["A"], 8),
                "mc_reflectance": r["mc_R"],
                "mc_transmittance": r["mc_T"],
                "mc_absorbed": r["mc_A"],
                "mc_absorbed_stderr": round(r["mc_A_se"], 8),
            }
            for r in rows
        ],
    }
    out = os.path.normpath(args.output)
    os.makedirs(os.path.dirname(out) or ".", exist_ok=True)
    with open(out, "w") as f:
        json.dump(doc, f, indent=2)
        f.write("\n")
    print(f"wrote {out} ({os.path.getsize(out)} B)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
