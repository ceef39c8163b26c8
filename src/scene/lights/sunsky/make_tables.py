#!/usr/bin/env python3
"""Regenerate the Hosek-Wilkie tables of src/scene/lights/sunsky.rs from the
data files Mitsuba 3 installs (mitsuba/data/sunsky/), as Mitsuba's RGB
variants (scalar_rgb, ...) load them.

Usage (Python with Mitsuba 3.9.1, e.g. ../shared/reference/tools/setup.sh):
    python make_tables.py [MITSUBA_SUNSKY_DATA_DIR]

Writes, beside this script, little-endian float32 arrays in row-major (C)
order, no header:
  sky_params_rgb.f32      [10 turbidity, 2 albedo, 6 control points, 3 RGB, 9 params]
                          = sunsky_datasets.bin "sky_params_rgb" (float64 -> float32)
  sky_radiance_rgb.f32    [10 turbidity, 2 albedo, 6 control points, 3 RGB]
                          = sunsky_datasets.bin "sky_rad_rgb" (float64 -> float32)
  sun_irradiance_rgb.f32  [10 turbidity, 30 elevations (2 + 3k degrees), 3 RGB]
                          derived from sampling_data.bin "sun_irradiance"
                          [10, 30, 11 wavelengths 320..720 nm] exactly as
                          Mitsuba's RGB mode does in SunskyEmitter::
                          update_irradiance_data:
                            spectrum_to_srgb(E, lambda) / MI_CIE_Y_NORMALIZATION
                          = mean over the 11 wavelengths of
                            linear_rgb_rec(lambda_i) * E_i
                          (Mitsuba converts after interpolating in turbidity and
                          elevation; the conversion is linear, so converting
                          each table entry first gives the same values up to
                          float rounding).

Mitsuba itself converts the float64 tables to float32 when it loads them
(BaseSunskyEmitter::load_field -> TensorXf), so these files hold the values
Mitsuba's scalar_rgb variant computes with. Only the standard library and
Mitsuba are used.
"""

import hashlib
import os
import struct
import sys

import mitsuba as mi

mi.set_variant("scalar_rgb")

HERE = os.path.dirname(os.path.abspath(__file__))
WAVELENGTHS = [320.0 + 40.0 * i for i in range(11)]  # sunsky.h WAVELENGTHS


def sha256(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def field(tensor_file, name, expected_shape):
    f = tensor_file[name]
    if "64" in str(f.dtype):
        t = f.to(mi.scalar_rgb.TensorXf64)
    else:
        t = f.to(mi.scalar_rgb.TensorXf)
    assert tuple(t.shape) == expected_shape, (name, t.shape, expected_shape)
    return [float(v) for v in t.array]


def write_f32(name, values, count):
    assert len(values) == count, (name, len(values), count)
    path = os.path.join(HERE, name)
    with open(path, "wb") as f:
        f.write(struct.pack("<%df" % count, *values))
    print("%s  %s  (%d float32)" % (sha256(path), name, count))


def main():
    data_dir = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        os.path.dirname(mi.__file__), "data", "sunsky")
    datasets_path = os.path.join(data_dir, "sunsky_datasets.bin")
    sampling_path = os.path.join(data_dir, "sampling_data.bin")
    print("Mitsuba", mi.__version__)
    for p in (datasets_path, sampling_path, os.path.join(data_dir, "LICENSE")):
        print("%s  %s" % (sha256(p), p))

    datasets = mi.TensorFile(datasets_path)
    sampling = mi.TensorFile(sampling_path)

    sky_params = field(datasets, "sky_params_rgb", (10, 2, 6, 3, 9))
    sky_rad = field(datasets, "sky_rad_rgb", (10, 2, 6, 3))
    sun_irr = field(sampling, "sun_irradiance", (10, 30, 11))

    # Rec. 709 colour matching functions at the model's wavelengths, as
    # spectrum_to_srgb evaluates them (0 outside [360, 830] nm, e.g. 320 nm).
    cmf = [mi.linear_rgb_rec(lam) for lam in WAVELENGTHS]
    sun_rgb = []
    for k in range(10 * 30):
        spectrum = sun_irr[11 * k: 11 * k + 11]
        for c in range(3):
            sun_rgb.append(sum(float(cmf[i][c]) * spectrum[i] for i in range(11)) / 11.0)

    write_f32("sky_params_rgb.f32", sky_params, 10 * 2 * 6 * 3 * 9)
    write_f32("sky_radiance_rgb.f32", sky_rad, 10 * 2 * 6 * 3)
    write_f32("sun_irradiance_rgb.f32", sun_rgb, 10 * 30 * 3)


if __name__ == "__main__":
    main()
