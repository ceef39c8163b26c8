#!/usr/bin/env python3
"""Generate radcache's example scenes (glTF 2.0 + one binary buffer each).

    python3 scenes/make_scenes.py            # writes every scene next to this script
    python3 scenes/make_scenes.py glossy_floor roughness_spheres   # only these

Standard library only; the output is deterministic: running the script again
regenerates byte-identical .gltf/.bin files (JSON keys in a fixed order, floats
rounded to float32 before they are written, no timestamps).

Conventions (as in scenes/cbox_glossy/cbox.gltf and glTF 2.0): metres, +Y up,
cameras look down their local −Z; triangles wind counter-clockwise seen from the
side their normal points to, so an emissive quad emits towards edge_u × edge_v
(one-sided: `doubleSided` false). Roughness is perceptual: GGX α = roughness².
Area lights are emissive quads with KHR_materials_emissive_strength
(emissiveFactor = normalised colour, emissiveStrength = radiance scale).
Purely diffuse surfaces set KHR_materials_specular specularFactor = 0, which
turns the glTF dielectric into a Lambertian BRDF with albedo baseColor.

Scenes written (each in scenes/NAME/NAME.gltf + NAME.bin):
  glossy_floor        a room with a glossy metal floor (α = 0.25) reflecting coloured walls
  roughness_spheres   two rows of 7 spheres, roughness 0.30 ... 1.00 (gold metal; plastic)
  measured_materials  three spheres in a box whose materials name BRDF library entries
The TOML descriptions (metal_rough_spheres/scene.toml, measured_materials/scene.toml)
are hand-written, not generated.
"""

import json
import math
import os
import struct
import sys

HERE = os.path.dirname(os.path.abspath(__file__))

# --------------------------------------------------------------------------- maths


def f32(x):
    """Round to the nearest float32 (what the .bin stores)."""
    return struct.unpack("<f", struct.pack("<f", float(x)))[0]


def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def mul(a, s):
    return (a[0] * s, a[1] * s, a[2] * s)


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def normalize(a):
    n = math.sqrt(dot(a, a))
    return (a[0] / n, a[1] / n, a[2] / n)


def rot_y(p, angle):
    c, s = math.cos(angle), math.sin(angle)
    return (c * p[0] + s * p[2], p[1], -s * p[0] + c * p[2])


def look_at_quaternion(eye, target, up=(0.0, 1.0, 0.0)):
    """Unit quaternion (x, y, z, w) turning a glTF camera (looking down −Z, +Y up)
    at `eye` towards `target`."""
    back = normalize(sub(eye, target))  # camera +Z
    right = normalize(cross(up, back))  # camera +X
    up2 = cross(back, right)  # camera +Y
    # Rotation matrix with columns right, up2, back.
    m00, m01, m02 = right[0], up2[0], back[0]
    m10, m11, m12 = right[1], up2[1], back[1]
    m20, m21, m22 = right[2], up2[2], back[2]
    tr = m00 + m11 + m22
    if tr > 0:
        s = 0.5 / math.sqrt(tr + 1.0)
        w, x, y, z = 0.25 / s, (m21 - m12) * s, (m02 - m20) * s, (m10 - m01) * s
    elif m00 > m11 and m00 > m22:
        s = 2.0 * math.sqrt(1.0 + m00 - m11 - m22)
        w, x, y, z = (m21 - m12) / s, 0.25 * s, (m01 + m10) / s, (m02 + m20) / s
    elif m11 > m22:
        s = 2.0 * math.sqrt(1.0 + m11 - m00 - m22)
        w, x, y, z = (m02 - m20) / s, (m01 + m10) / s, 0.25 * s, (m12 + m21) / s
    else:
        s = 2.0 * math.sqrt(1.0 + m22 - m00 - m11)
        w, x, y, z = (m10 - m01) / s, (m02 + m20) / s, (m12 + m21) / s, 0.25 * s
    n = math.sqrt(x * x + y * y + z * z + w * w)
    return [x / n, y / n, z / n, w / n]


# ------------------------------------------------------------------------ geometry


class Geometry:
    """An indexed triangle list with per-vertex normals."""

    def __init__(self):
        self.positions = []
        self.normals = []
        self.indices = []

    def triangles(self):
        return len(self.indices) // 3

    def extend(self, other):
        base = len(self.positions)
        self.positions += other.positions
        self.normals += other.normals
        self.indices += [base + i for i in other.indices]
        return self


def quad(corner, edge_u, edge_v):
    """Rectangle corner, corner+u, corner+u+v, corner+v; faces (and, if emissive,
    emits) towards u × v."""
    g = Geometry()
    n = normalize(cross(edge_u, edge_v))
    g.positions = [corner, add(corner, edge_u), add(add(corner, edge_u), edge_v), add(corner, edge_v)]
    g.normals = [n] * 4
    g.indices = [0, 1, 2, 0, 2, 3]
    return g


def box(center, size, yaw=0.0):
    """Closed box (outward faces) with flat normals, rotated by `yaw` about +Y.
    `center` is the centre of the bottom face."""
    hx, hy, hz = size[0] / 2, size[1], size[2] / 2

    def p(x, y, z):
        return add(rot_y((x, y, z), yaw), center)

    def d(x, y, z):
        return rot_y((x, y, z), yaw)

    g = Geometry()
    # (corner, edge_u, edge_v) with u × v pointing out of the box
    faces = [
        (p(-hx, 0, hz), d(2 * hx, 0, 0), d(0, hy, 0)),  # +z
        (p(hx, 0, -hz), d(-2 * hx, 0, 0), d(0, hy, 0)),  # -z
        (p(hx, 0, hz), d(0, 0, -2 * hz), d(0, hy, 0)),  # +x
        (p(-hx, 0, -hz), d(0, 0, 2 * hz), d(0, hy, 0)),  # -x
        (p(-hx, hy, hz), d(2 * hx, 0, 0), d(0, 0, -2 * hz)),  # +y
        (p(-hx, 0, -hz), d(2 * hx, 0, 0), d(0, 0, 2 * hz)),  # -y
    ]
    for c, u, v in faces:
        g.extend(quad(c, u, v))
    return g


def uv_sphere(radius, n_lat=32, n_lon=64):
    """UV sphere centred at the origin with smooth (analytic) normals: n_lat
    latitude bands × n_lon longitude segments; the pole bands are triangle fans
    (no degenerate triangles): 2·n_lon·(n_lat − 1) triangles."""
    g = Geometry()
    for i in range(n_lat + 1):
        theta = math.pi * i / n_lat
        st, ct = math.sin(theta), math.cos(theta)
        for j in range(n_lon + 1):
            phi = 2.0 * math.pi * j / n_lon
            n = (st * math.sin(phi), ct, st * math.cos(phi))
            if i == 0 or i == n_lat:
                n = (0.0, ct, 0.0)
            g.normals.append(n)
            g.positions.append(mul(n, radius))
    row = n_lon + 1
    for i in range(n_lat):
        for j in range(n_lon):
            a = i * row + j  # upper-left (towards +Y)
            b = a + row  # lower-left
            # counter-clockwise seen from outside: phi grows towards +x from +z
            if i != 0:
                g.indices += [a, b, a + 1]
            if i != n_lat - 1:
                g.indices += [a + 1, b, b + 1]
    return g


# ---------------------------------------------------------------------- glTF writer


class Gltf:
    def __init__(self, name, generator="scenes/make_scenes.py"):
        self.name = name
        self.bin = bytearray()
        self.doc = {
            "asset": {"version": "2.0", "generator": generator},
            "extensionsUsed": [],
            "scene": 0,
            "scenes": [{"nodes": []}],
            "nodes": [],
            "meshes": [],
            "materials": [],
            "cameras": [],
            "accessors": [],
            "bufferViews": [],
            "buffers": [],
        }
        self.material_index = {}
        self.triangle_count = 0
        self.geometry_cache = {}

    def _use(self, ext):
        if ext not in self.doc["extensionsUsed"]:
            self.doc["extensionsUsed"].append(ext)

    def _view(self, data, target):
        while len(self.bin) % 4:
            self.bin.append(0)
        view = {"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data), "target": target}
        self.bin += data
        self.doc["bufferViews"].append(view)
        return len(self.doc["bufferViews"]) - 1

    def _vec3_accessor(self, values):
        flat = [f32(c) for v in values for c in v]
        data = struct.pack("<%df" % len(flat), *flat)
        view = self._view(data, 34962)
        acc = {
            "bufferView": view,
            "componentType": 5126,
            "count": len(values),
            "type": "VEC3",
            "min": [min(flat[k::3]) for k in range(3)],
            "max": [max(flat[k::3]) for k in range(3)],
        }
        self.doc["accessors"].append(acc)
        return len(self.doc["accessors"]) - 1

    def _index_accessor(self, indices):
        data = struct.pack("<%dI" % len(indices), *indices)
        view = self._view(data, 34963)
        self.doc["accessors"].append(
            {"bufferView": view, "componentType": 5125, "count": len(indices), "type": "SCALAR"}
        )
        return len(self.doc["accessors"]) - 1

    def material(self, name, base_color, metallic=0.0, roughness=1.0, diffuse_only=False,
                 emission=None, brdf=None):
        """A metallic-roughness material. `emission` = (rgb, strength): emissiveFactor
        rgb (max component 1) times KHR_materials_emissive_strength. `diffuse_only`
        sets KHR_materials_specular specularFactor 0 (Lambertian). `brdf` adds the
        extras key "radcache_brdf" (a BRDF library entry name)."""
        m = {
            "name": name,
            "doubleSided": False,
            "pbrMetallicRoughness": {
                "baseColorFactor": [float(c) for c in base_color] + [1.0],
                "metallicFactor": float(metallic),
                "roughnessFactor": float(roughness),
            },
        }
        ext = {}
        if diffuse_only:
            self._use("KHR_materials_specular")
            ext["KHR_materials_specular"] = {"specularFactor": 0.0}
        if emission is not None:
            rgb, strength = emission
            m["emissiveFactor"] = [float(c) for c in rgb]
            if strength != 1.0:
                self._use("KHR_materials_emissive_strength")
                ext["KHR_materials_emissive_strength"] = {"emissiveStrength": float(strength)}
        if ext:
            m["extensions"] = ext
        if brdf is not None:
            m["extras"] = {"radcache_brdf": brdf}
        self.doc["materials"].append(m)
        self.material_index[name] = len(self.doc["materials"]) - 1
        return self.material_index[name]

    def mesh(self, name, geometry, material, translation=None, share_key=None):
        """A node + mesh with one triangle primitive. Meshes with the same
        `share_key` reuse one set of accessors (instancing by node translation)."""
        if share_key is not None and share_key in self.geometry_cache:
            pos, nrm, idx = self.geometry_cache[share_key]
        else:
            pos = self._vec3_accessor(geometry.positions)
            nrm = self._vec3_accessor(geometry.normals)
            idx = self._index_accessor(geometry.indices)
            if share_key is not None:
                self.geometry_cache[share_key] = (pos, nrm, idx)
        self.doc["meshes"].append({
            "name": name,
            "primitives": [{
                "attributes": {"POSITION": pos, "NORMAL": nrm},
                "indices": idx,
                "material": self.material_index[material],
                "mode": 4,
            }],
        })
        node = {"name": name, "mesh": len(self.doc["meshes"]) - 1}
        if translation is not None:
            node["translation"] = [f32(c) for c in translation]
        self._node(node)
        self.triangle_count += geometry.triangles()

    def camera(self, eye, target, yfov_degrees, aspect_ratio):
        self.doc["cameras"].append({
            "name": "camera",
            "type": "perspective",
            "perspective": {
                "yfov": math.radians(yfov_degrees),
                "aspectRatio": float(aspect_ratio),
                "znear": 0.01,
                "zfar": 100.0,
            },
        })
        self._node({
            "name": "camera",
            "camera": len(self.doc["cameras"]) - 1,
            "translation": [float(c) for c in eye],
            "rotation": look_at_quaternion(eye, target),
        })

    def _node(self, node):
        self.doc["nodes"].append(node)
        self.doc["scenes"][0]["nodes"].append(len(self.doc["nodes"]) - 1)

    def write(self, folder):
        os.makedirs(folder, exist_ok=True)
        while len(self.bin) % 4:
            self.bin.append(0)
        bin_name = self.name + ".bin"
        self.doc["buffers"] = [{"uri": bin_name, "byteLength": len(self.bin)}]
        if not self.doc["extensionsUsed"]:
            del self.doc["extensionsUsed"]
        with open(os.path.join(folder, bin_name), "wb") as f:
            f.write(bytes(self.bin))
        with open(os.path.join(folder, self.name + ".gltf"), "w", newline="\n") as f:
            json.dump(self.doc, f, indent=1)
            f.write("\n")
        return self.triangle_count


def emission_of(rgb, radiance):
    """(normalised colour, strength) for a light of radiance `radiance` × rgb/max(rgb)."""
    m = max(rgb)
    return ([c / m for c in rgb], radiance)


# -------------------------------------------------------------------------- scenes


def glossy_floor():
    """A closed room (2.4 wide × 2.6 high × 4.4 deep m) with a glossy floor —
    light-grey metal (base colour 0.9), roughness 0.5 (GGX α = 0.25) — reflecting
    strongly coloured Lambertian walls (left red, right green, back wall split
    yellow | blue, front blue behind the camera), a dark-grey ceiling and a white box. A 1.4 × 1.0 m
    ceiling light hangs above the camera, so the floor seen by the camera shows
    the blurred reflections of the walls and the box rather than the light's own
    highlight. The camera stands 0.75 m high at the front wall and looks down
    the room."""
    g = Gltf("glossy_floor")
    x0, x1, y1, z0, z1 = -1.2, 1.2, 2.6, -3.2, 1.2
    W, H, D = x1 - x0, y1, z1 - z0
    g.material("floor_glossy_metal", [0.90, 0.90, 0.90], metallic=1.0, roughness=0.5)
    g.material("white", [0.75, 0.75, 0.75], diffuse_only=True)
    g.material("ceiling_grey", [0.10, 0.10, 0.10], diffuse_only=True)
    g.material("red", [0.75, 0.06, 0.05], diffuse_only=True)
    g.material("green", [0.08, 0.55, 0.10], diffuse_only=True)
    g.material("blue", [0.06, 0.14, 0.70], diffuse_only=True)
    g.material("yellow", [0.80, 0.55, 0.05], diffuse_only=True)
    g.material("light", [0.0, 0.0, 0.0], diffuse_only=True,
               emission=emission_of([1.0, 0.88, 0.72], GLOSSY_FLOOR_RADIANCE))
    # Surfaces face into the room.
    g.mesh("floor", quad((x0, 0.0, z1), (W, 0, 0), (0, 0, -D)), "floor_glossy_metal")
    g.mesh("ceiling", quad((x0, y1, z0), (W, 0, 0), (0, 0, D)), "ceiling_grey")
    # The back wall is split: left half yellow, right half blue; the sharp boundary
    # shows up in the floor as a blurred yellow-to-blue transition.
    g.mesh("back_yellow", quad((x0, 0.0, z0), (W / 2, 0, 0), (0, H, 0)), "yellow")
    g.mesh("back_blue", quad((0.0, 0.0, z0), (W / 2, 0, 0), (0, H, 0)), "blue")
    g.mesh("front_blue", quad((x1, 0.0, z1), (-W, 0, 0), (0, H, 0)), "blue")
    g.mesh("left_red", quad((x0, 0.0, z1), (0, 0, -D), (0, H, 0)), "red")
    g.mesh("right_green", quad((x1, 0.0, z0), (0, 0, D), (0, H, 0)), "green")
    g.mesh("white_box", box((-0.45, 0.0, -2.1), (0.6, 1.1, 0.6), math.radians(20.0)), "white")
    # Light 1 mm below the ceiling, facing down: u = +x, v = +z → u × v = −y.
    g.mesh("light", quad((-0.7, y1 - 0.001, 0.1), (1.4, 0, 0), (0, 0, 1.0)), "light")
    g.camera(eye=(0.0, 0.75, 1.0), target=(0.0, 0.55, -3.2), yfov_degrees=58.0, aspect_ratio=1.0)
    return g


ROUGHNESS_SWEEP = [0.30, 0.42, 0.53, 0.65, 0.77, 0.88, 1.00]


def roughness_spheres():
    """Two rows of 7 UV spheres (32 × 64 segments, smooth normals, r = 0.25 m)
    with roughness 0.30 … 1.00 (α = 0.09 … 1): front row gold metal, back row
    red plastic (dielectric, F0 = 0.04), on a light-grey Lambertian floor in front
    of a blue back wall, lit by a 2.4 × 0.6 m rectangular light above the rows
    tilted towards them."""
    g = Gltf("roughness_spheres")
    g.material("floor_grey", [0.55, 0.55, 0.55], diffuse_only=True)
    g.material("wall_blue", [0.08, 0.22, 0.55], diffuse_only=True)
    for k, r in enumerate(ROUGHNESS_SWEEP):
        g.material("gold_r%03d" % round(100 * r), [1.0, 0.766, 0.336], metallic=1.0, roughness=r)
    for k, r in enumerate(ROUGHNESS_SWEEP):
        g.material("plastic_r%03d" % round(100 * r), [0.40, 0.035, 0.03], metallic=0.0, roughness=r)
    g.material("light", [0.0, 0.0, 0.0], diffuse_only=True,
               emission=emission_of([1.0, 0.95, 0.88], ROUGHNESS_SPHERES_RADIANCE))
    g.mesh("floor", quad((-8.0, 0.0, 6.0), (16.0, 0, 0), (0, 0, -7.5)), "floor_grey")
    g.mesh("back_wall", quad((-8.0, 0.0, -1.5), (16.0, 0, 0), (0, 6.0, 0)), "wall_blue")
    radius, spacing = 0.25, 0.62
    sphere = uv_sphere(radius, 32, 64)
    n = len(ROUGHNESS_SWEEP)
    for row, (prefix, z) in enumerate([("gold", 0.4), ("plastic", -0.5)]):
        for k, r in enumerate(ROUGHNESS_SWEEP):
            x = (k - (n - 1) / 2) * spacing
            name = "%s_r%03d" % (prefix, round(100 * r))
            g.mesh("sphere_" + name, sphere, name, translation=(x, radius, z), share_key="sphere")
    # Light: 2.4 × 0.6 m centred 2.4 m above (0, 1) in front of the rows, tilted
    # 30° towards them (normal = u × v points down and back, towards −z).
    tilt = math.radians(30.0)
    edge_u = (2.4, 0.0, 0.0)
    edge_v = (0.0, -0.6 * math.sin(tilt), 0.6 * math.cos(tilt))  # u × v = (0, −cos, −sin)
    corner = (-1.2, 2.4 - 0.5 * edge_v[1], 1.0 - 0.5 * edge_v[2])
    g.mesh("light", quad(corner, edge_u, edge_v), "light")
    g.camera(eye=(0.0, 2.1, 4.6), target=(0.0, 0.22, -0.05), yfov_degrees=28.0, aspect_ratio=2.0)
    return g


# Library entries the three spheres of measured_materials bind to
# (brdfs/NAME.toml); the glTF factors are a fallback approximating each one.
MEASURED = [
    # node, material name, brdf entry, fallback base colour, metallic, roughness
    ("sphere_left", "sphere_left", "rgl-paper-white", [0.80, 0.80, 0.78], 0.0, 1.0),
    ("sphere_middle", "sphere_middle", "sgd-gold-metallic-paint", [0.85, 0.62, 0.30], 1.0, 0.45),
    ("sphere_right", "sphere_right", "sgd-blue-acrylic", [0.05, 0.12, 0.45], 0.0, 0.35),
]


def measured_materials():
    """Three UV spheres (r = 0.3 m) in an open-front box; each sphere material
    carries extras {"radcache_brdf": NAME} binding a BRDF library entry, with
    glTF factors as the fallback. Walls Lambertian (white, muted red/green)."""
    g = Gltf("measured_materials")
    g.material("white", [0.72, 0.72, 0.70], diffuse_only=True)
    g.material("floor_white", [0.72, 0.72, 0.70], diffuse_only=True)  # own name for scene.toml
    g.material("red", [0.55, 0.10, 0.08], diffuse_only=True)
    g.material("green", [0.12, 0.40, 0.12], diffuse_only=True)
    for _node, mat, brdf, color, metallic, roughness in MEASURED:
        g.material(mat, color, metallic=metallic, roughness=roughness, brdf=brdf)
    g.material("light", [0.0, 0.0, 0.0], diffuse_only=True,
               emission=emission_of([1.0, 0.92, 0.80], MEASURED_RADIANCE))
    x0, x1, y1, z0, z1 = -1.2, 1.2, 1.8, -1.2, 1.2
    W, H, D = x1 - x0, y1, z1 - z0
    # The floor runs 1.8 m out of the open front so that it fills the bottom of the view.
    g.mesh("floor", quad((x0, 0.0, z1 + 1.8), (W, 0, 0), (0, 0, -D - 1.8)), "floor_white")
    g.mesh("ceiling", quad((x0, y1, z0), (W, 0, 0), (0, 0, D)), "white")
    g.mesh("back", quad((x0, 0.0, z0), (W, 0, 0), (0, H, 0)), "white")
    g.mesh("left_red", quad((x0, 0.0, z1), (0, 0, -D), (0, H, 0)), "red")
    g.mesh("right_green", quad((x1, 0.0, z0), (0, 0, D), (0, H, 0)), "green")
    g.mesh("light", quad((-0.4, y1 - 0.001, -0.4), (0.8, 0, 0), (0, 0, 0.8)), "light")
    sphere = uv_sphere(0.3, 32, 64)
    for k, (node, mat, *_rest) in enumerate(MEASURED):
        g.mesh(node, sphere, mat, translation=((k - 1) * 0.75, 0.3, -0.1), share_key="sphere")
    g.camera(eye=(0.0, 0.9, 4.0), target=(0.0, 0.6, 0.0), yfov_degrees=36.0, aspect_ratio=1.0)
    return g


# Light radiance scales (emissiveStrength), chosen by test renders for a sensible
# exposure of the PNG preview at --exposure 0.
GLOSSY_FLOOR_RADIANCE = 15.0
ROUGHNESS_SPHERES_RADIANCE = 10.0
MEASURED_RADIANCE = 9.0

SCENES = {
    "glossy_floor": glossy_floor,
    "roughness_spheres": roughness_spheres,
    "measured_materials": measured_materials,
}


def main(argv):
    names = argv[1:] or list(SCENES)
    for name in names:
        if name not in SCENES:
            sys.exit("error: unknown scene %r (known: %s)" % (name, ", ".join(SCENES)))
        g = SCENES[name]()
        tris = g.write(os.path.join(HERE, name))
        print("%s: %d triangles, %d materials, %d bytes of buffer"
              % (name, tris, len(g.doc["materials"]), len(g.bin)))


if __name__ == "__main__":
    main(sys.argv)
