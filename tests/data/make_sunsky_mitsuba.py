#!/usr/bin/env python3
"""Reference radiance of Mitsuba 3.9.1's `sunsky` emitter for tests/sunsky.rs.

Usage (Python with Mitsuba 3.9.1, e.g. ../shared/reference/tools/setup.sh):
    python tests/data/make_sunsky_mitsuba.py > tests/data/sunsky_mitsuba.csv

For each parameter set below this builds a `sunsky` emitter in the scalar_rgb
variant with `sun_direction` given in world space and `to_world` rotating
Mitsuba's local +Z (the emitter's zenith) onto radcache's world +Y, then calls
the emitter's own `eval` for a list of world directions (zenith, near the
horizon, a grid, near and opposite the sun, inside the sun's disk, below the
horizon). Each CSV row: the parameters, the world direction d (float32 values,
printed exactly) and Mitsuba's RGB radiance seen looking along d. Only the
standard library and Mitsuba are used.
"""

import math
import struct
import sys

import drjit as dr
import mitsuba as mi

mi.set_variant("scalar_rgb")
# The "sun below the horizon" warning would land in the CSV (stdout).
mi.set_log_level(mi.LogLevel.Error)

# Mitsuba's local +Z -> world +Y (local +X -> +X, local +Y -> -Z).
TO_WORLD = mi.ScalarTransform4f().rotate([1, 0, 0], -90)


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


def normalize(v):
    n = math.sqrt(sum(c * c for c in v))
    return [c / n for c in v]


def from_elevation_azimuth(elevation_deg, azimuth_deg):
    """radcache's convention: azimuth from -Z toward +X, +Y up."""
    e, a = math.radians(elevation_deg), math.radians(azimuth_deg)
    return [math.cos(e) * math.sin(a), math.sin(e), -math.cos(e) * math.cos(a)]


def rotate_toward(d, target, angle):
    """d turned by `angle` radians toward `target` (in their common plane)."""
    dot = sum(a * b for a, b in zip(d, target))
    perp = normalize([t - dot * a for a, t in zip(d, target)])
    c, s = math.cos(angle), math.sin(angle)
    return [c * a + s * p for a, p in zip(d, perp)]


# name, turbidity, albedo (RGB), sun elevation, sun azimuth (deg), sun_scale,
# sky_scale, sun_aperture (deg, full angle)
CASES = [
    ("t2_a0_e5", 2.0, (0.0, 0.0, 0.0), 5.0, 30.0, 1.0, 1.0, 0.5358),
    ("t3_a03_e20", 3.0, (0.3, 0.3, 0.3), 20.0, 0.0, 1.0, 1.0, 0.5358),
    ("t6_argb_e45", 6.0, (0.1, 0.5, 0.9), 45.0, 120.0, 1.0, 1.0, 0.5358),
    ("t9_a03_e80_scaled", 9.0, (0.3, 0.3, 0.3), 80.0, -60.0, 0.5, 2.0, 0.5358),
    ("t4.5_a07_e33_ap2", 4.5, (0.7, 0.7, 0.7), 33.0, 200.0, 1.0, 1.0, 2.0),
    ("t1_a1_e1", 1.0, (1.0, 1.0, 1.0), 1.0, 75.0, 1.0, 1.0, 0.5358),
    ("t10_a02_e89.5_ap10", 10.0, (0.2, 0.2, 0.2), 89.5, 10.0, 1.0, 1.0, 10.0),
    ("t3_sun_below", 3.0, (0.3, 0.3, 0.3), -5.0, 0.0, 1.0, 1.0, 0.5358),
]


def directions(sun, half_aperture):
    """(label, world direction) pairs for one sun."""
    up = [0.0, 1.0, 0.0]
    sun_az = math.degrees(math.atan2(sun[0], -sun[2]))
    sun_el = math.degrees(math.asin(max(-1.0, min(1.0, sun[1]))))
    out = [("zenith", up)]
    for el in (0.5, 2.0):
        for az in (0.0, 90.0, 180.0, 270.0):
            out.append(("horizon_e%g_a%g" % (el, az), from_elevation_azimuth(el, az)))
    for el in (10.0, 30.0, 60.0):
        for az in (45.0, 135.0, 225.0, 315.0):
            out.append(("grid_e%g_a%g" % (el, az), from_elevation_azimuth(el, az)))
    if sun_el > 0.0:
        # Inside the sun's disk: the centre and 0.3 of the half aperture off it.
        target = up if sun_el < 89.0 else from_elevation_azimuth(0.0, sun_az)
        out.append(("sun_centre", sun))
        out.append(("sun_disk", rotate_toward(sun, target, 0.3 * half_aperture)))
        # Just outside the disk and the circumsolar region.
        offsets = (1.5, 1.5 + math.radians(1.5) / half_aperture, 1.5 + math.radians(8.0) / half_aperture)
        for k, off in enumerate(o * half_aperture for o in offsets):
            out.append(("near_sun_%d" % k, rotate_toward(sun, target, off)))
        out.append(("opposite_sun", from_elevation_azimuth(max(sun_el, 1.0), sun_az + 180.0)))
    for el, az in ((-10.0, 0.0), (-45.0, 90.0), (-90.0, 0.0)):
        out.append(("below_e%g_a%g" % (el, az), from_elevation_azimuth(el, az)))
    return out


def main():
    w = sys.stdout
    w.write("# Mitsuba %s scalar_rgb sunsky eval; tests/data/make_sunsky_mitsuba.py\n"
            % mi.__version__)
    w.write("case,turbidity,albedo_r,albedo_g,albedo_b,sun_x,sun_y,sun_z,sun_scale,"
            "sky_scale,aperture_deg,label,dir_x,dir_y,dir_z,r,g,b\n")
    inverse = TO_WORLD.inverse()
    for name, turb, albedo, el, az, sun_scale, sky_scale, aperture in CASES:
        sun = [f32(c) for c in from_elevation_azimuth(el, az)]
        emitter = mi.load_dict({
            "type": "sunsky",
            "sun_direction": sun,
            "to_world": TO_WORLD,
            "turbidity": turb,
            "albedo": {"type": "rgb", "value": list(albedo)},
            "sun_scale": sun_scale,
            "sky_scale": sky_scale,
            "sun_aperture": aperture,
        })
        half = math.radians(0.5 * aperture)
        for label, d in directions(sun, half):
            d = [f32(c) for c in normalize(d)]
            v = mi.ScalarVector3f(d)
            # The frame mapping: Mitsuba's local cos(theta) is world d.y.
            local = inverse @ v
            assert abs(local[2] - d[1]) < 1e-6, (local, d)
            si = dr.zeros(mi.SurfaceInteraction3f)
            si.wi = -mi.Vector3f(d)
            rgb = emitter.eval(si)
            fields = [name, "%g" % turb] + ["%g" % a for a in albedo]
            fields += ["%.9g" % c for c in sun]
            fields += ["%g" % sun_scale, "%g" % sky_scale, "%g" % aperture, label]
            fields += ["%.9g" % c for c in d]
            fields += ["%.9g" % rgb[i] for i in range(3)]
            w.write(",".join(fields) + "\n")


if __name__ == "__main__":
    main()
