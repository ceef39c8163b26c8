#!/usr/bin/env python3
"""Golden values of the hemispherical harmonics (HSH) basis for tests/hsh.rs.

Writes tests/data/hsh_golden.csv: H_l^m(z, phi), z = cos(theta), for l = 0..9,
m = -l..l at a fixed set of directions, independent of the Rust code, and prints the
relative L2 truncation errors of Phong lobes that tests/hsh.rs quotes:

    H_l^m = sqrt(2) K_l^m cos(m phi) P_l^m(2 cos(theta) - 1)      (m > 0)
            K_l^0 P_l^0(2 cos(theta) - 1)                          (m = 0)
            sqrt(2) K_l^|m| sin(|m| phi) P_l^|m|(2 cos(theta) - 1) (m < 0)
    K_l^m = sqrt((2l + 1) / (2 pi) * (l - |m|)! / (l + |m|)!)

(Gautron, Krivanek, Pattanaik, Bouatouch, EGSR 2004, section 3), with
P_l^m = scipy.special.lpmv(m, l, x), which includes the Condon-Shortley phase
(-1)^m, the convention of radcache::hsh. Factorials are exact integers
(math.factorial). The script also checks the orthonormality of the values it
writes by a Gauss-Legendre x uniform-phi rule over the hemisphere.

Made with Python 3.11.7, numpy 2.4.6, scipy 1.17.1:
    python3 -m venv /tmp/hshvenv && /tmp/hshvenv/bin/pip install numpy scipy
    /tmp/hshvenv/bin/python tests/data/make_hsh_golden.py
"""

import csv
import math
import os

import numpy as np
import scipy
from scipy.special import lpmv

BANDS = 10


def hsh(l, m, theta, phi, z=None):
    """H_l^m at (theta, phi) (or at z = cos(theta) if given); numpy arrays broadcast."""
    am = abs(m)
    k = math.sqrt((2 * l + 1) / (2 * math.pi) * math.factorial(l - am) / math.factorial(l + am))
    if z is None:
        z = np.cos(theta)
    p = lpmv(am, l, 2.0 * z - 1.0)
    if m > 0:
        return math.sqrt(2.0) * k * np.cos(am * phi) * p
    if m < 0:
        return math.sqrt(2.0) * k * np.sin(am * phi) * p
    return k * p


def directions():
    """(z, phi): the pole, the horizon, next to both, and a spread in between.

    z = cos(theta) is given (not theta) and is a short binary fraction, so
    that x = 2z - 1 is exact in floating point: near the horizon
    P_l^m(x) ~ sqrt(1 - x^2) and rounding x would cost ~1e-8 absolute."""
    out = [(1.0, 0.0), (0.0, 0.0), (0.0, 1.0), (1023 / 1024, 2.0), (1 / 1024, -2.5)]
    zs = [0.984375, 0.9375, 0.8125, 0.625, 0.34375, 0.125]
    phis = [-3.0, -1.3, 0.4, 1.7, 2.9]
    for i, z in enumerate(zs):
        for j in range(2):
            out.append((z, phis[(i + 2 * j) % len(phis)]))
    return out


def check_orthonormality():
    x, w = np.polynomial.legendre.leggauss(40)
    z = 0.5 * (x + 1.0)
    wz = 0.5 * w
    nphi = 40
    phi = 2 * math.pi * (np.arange(nphi) + 0.5) / nphi
    zz, pp = np.meshgrid(z, phi, indexing="ij")
    ww = np.outer(wz, np.full(nphi, 2 * math.pi / nphi))
    tt = np.arccos(zz)
    funcs = [hsh(l, m, tt, pp) for l in range(BANDS) for m in range(-l, l + 1)]
    gram = np.array([[np.sum(ww * a * b) for b in funcs] for a in funcs])
    err = np.max(np.abs(gram - np.eye(len(funcs))))
    assert err < 1e-10, err
    return err


def phong_truncation_errors(exponent, theta_o):
    """Relative L2 errors ||f - P_n f|| / ||f||, n = 1..BANDS, of the Phong lobe
    max(0, r . w)^e cos(theta) (r the mirror direction of wo at theta_o in the
    xz-plane), by Gauss-Legendre in sqrt(cos theta) x uniform phi (200 x 256)."""
    x, w = np.polynomial.legendre.leggauss(200)
    s = 0.5 * (x + 1.0)
    z = s * s
    wz = 0.5 * w * 2.0 * s
    nphi = 256
    phi = 2 * math.pi * (np.arange(nphi) + 0.5) / nphi
    zz, pp = np.meshgrid(z, phi, indexing="ij")
    ww = np.outer(wz, np.full(nphi, 2 * math.pi / nphi))
    tt = np.arccos(zz)
    r = np.array([-math.sin(theta_o), 0.0, math.cos(theta_o)])
    d = np.stack([np.sin(tt) * np.cos(pp), np.sin(tt) * np.sin(pp), zz])
    f = np.maximum(0.0, np.tensordot(r, d, 1)) ** exponent * zz
    norm = np.sum(ww * f * f)
    reconstruction = np.zeros_like(f)
    out = []
    for l in range(BANDS):
        for m in range(-l, l + 1):
            h = hsh(l, m, tt, pp)
            reconstruction += np.sum(ww * f * h) * h
        out.append(math.sqrt(np.sum(ww * (f - reconstruction) ** 2) / norm))
    return out


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    path = os.path.join(here, "hsh_golden.csv")
    with open(path, "w", newline="") as f:
        out = csv.writer(f, lineterminator="\n")
        out.writerow(["z", "phi", "l", "m", "value"])
        for z, phi in directions():
            for l in range(BANDS):
                for m in range(-l, l + 1):
                    out.writerow([repr(z), repr(phi), l, m, repr(float(hsh(l, m, None, phi, z=z)))])
    err = check_orthonormality()
    print(f"wrote {path} (numpy {np.__version__}, scipy {scipy.__version__}); max |Gram - I| = {err:.1e}")
    # The "known figures" of tests/hsh.rs (printed, not written).
    for exponent, theta_o_deg in [(20, 0.0), (5, 0.0), (20, 45.0)]:
        errors = phong_truncation_errors(exponent, math.radians(theta_o_deg))
        figures = ", ".join(f"n={n}: {100 * e:.4f} %" for n, e in enumerate(errors, start=1) if n >= 3)
        print(f"Phong e={exponent} theta_o={theta_o_deg:g} deg, relative L2 error: {figures}")


if __name__ == "__main__":
    main()
