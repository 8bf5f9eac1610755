#!/usr/bin/env python3
"""Writes the example jobs of examples/ (each a job a user can post as is, API.md).

Run from anywhere: python3 examples/make_examples.py. The files are committed; rerun after
changing a generator here. Standard library only.
"""
import json
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))


def write(name, job):
    path = os.path.join(HERE, name + ".json")
    with open(path, "w") as f:
        json.dump(job, f, indent=1)
        f.write("\n")
    print("wrote", path)


def hybrid_saddle(n=8):
    """A square sheet over a saddle: quads on the left half, triangles on the right, a sharp
    inner crease across the middle (a feature curve from boundary to boundary) and a listed
    corner on the boundary."""
    idx = lambda i, j: j * (n + 1) + i
    vertices = []
    for j in range(n + 1):
        for i in range(n + 1):
            x, y = i / n - 0.5, j / n - 0.5
            vertices.append([round(x, 6), round(y, 6), round(0.6 * (x * x - y * y), 6)])
    faces = []
    for j in range(n):
        for i in range(n):
            a, b, c, d = idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)
            if i < n // 2:
                faces.append([a, b, c, d])
            elif (i + j) % 2 == 0:
                faces += [[a, b, c], [a, c, d]]
            else:
                faces += [[a, b, d], [b, c, d]]
    crease = [idx(i, n // 2) for i in range(n + 1)]
    return {
        "name": "hybrid-saddle",
        "mesh": {"vertices": vertices, "faces": faces},
        "curves": [{"vertices": crease}],
        "corners": [idx(n // 2, 0)],
        "flow": {"type": "none"},
        "output": {"format": "glb", "surface": "limit", "level": 3},
    }


def bspline_mean_radius(n, samples=2000):
    """Mean distance from the axis of the periodic cubic B-spline whose control points lie on
    a regular n-gon of radius 1 (averaged over the curve parameter)."""
    a = 2 * math.pi / n
    total = 0.0
    for i in range(samples):
        t = (i + 0.5) / samples
        b = [(1 - t) ** 3 / 6, (4 - 6 * t * t + 3 * t ** 3) / 6, (1 + 3 * t + 3 * t * t - 3 * t ** 3) / 6, t ** 3 / 6]
        x = sum(b[l] * math.cos((l - 1) * a) for l in range(4))
        y = sum(b[l] * math.sin((l - 1) * a) for l in range(4))
        total += math.hypot(x, y)
    return total / samples


def catenoid(around=32, along=8, R=1.0, h=0.4):
    """Two coaxial circles of radius R at z = -h, +h as boundary curves, a hybrid tube between
    them (quads on one half, triangles on the other): mean curvature flow makes the catenoid
    r = c cosh(z/c), area pi c (2h + c sinh(2h/c)) = 4.88379 for R = 1, h = 0.4. The boundary
    rings are scaled so that the limit B-spline curves have mean radius R."""
    scale = 1 / bspline_mean_radius(around)
    vertices = []
    for j in range(along + 1):
        for i in range(around):
            a = 2 * math.pi * i / around
            r = R * scale if j in (0, along) else R
            vertices.append([round(r * math.cos(a), 12), round(r * math.sin(a), 12), round(-h + 2 * h * j / along, 12)])
    faces = []
    for j in range(along):
        for i in range(around):
            a, b = j * around + i, j * around + (i + 1) % around
            c, d = b + around, a + around
            if 2 * i >= around:
                faces += [[a, b, c], [a, c, d]]
            else:
                faces.append([a, b, c, d])
    return {
        "name": "catenoid",
        "mesh": {"vertices": vertices, "faces": faces},
        "flow": {"type": "mean_curvature", "time_step": 1.0, "max_steps": 100, "tolerance": 1e-7,
                 "quadrature_level": 1},
        "output": {"format": "glb", "surface": "limit", "level": 3},
    }


def spherical_cap(around=24, rings=6, alpha_degrees=30.0):
    """A flat unit disk (a fan of triangles around the centre, rings of quads) whose boundary
    circle carries outward co-normals tilted alpha below the plane: the Willmore flow bends it
    into the cap of the sphere of radius 1/sin(alpha): depth (1 - cos a)/sin a = 0.267949 and
    integral of H^2 = 2 pi (1 - cos a) = 0.841787 for 30 degrees. The seed's G1 control."""
    alpha = math.radians(alpha_degrees)
    scale = 1 / bspline_mean_radius(around)
    vertices = [[0.0, 0.0, 0.0]]
    for j in range(1, rings + 1):
        for i in range(around):
            a = 2 * math.pi * (i + 0.5 * (j % 2)) / around
            r = j / rings * (scale if j == rings else 1.0)
            vertices.append([round(r * math.cos(a), 12), round(r * math.sin(a), 12), 0.0])
    v = lambda j, i: 1 + (j - 1) * around + i % around
    faces = [[0, v(1, i), v(1, i + 1)] for i in range(around)]
    for j in range(1, rings):
        faces += [[v(j, i), v(j + 1, i), v(j + 1, i + 1), v(j, i + 1)] for i in range(around)]
    boundary = [v(rings, i) for i in range(around)]
    conormals = []
    for b in boundary:
        x, y, _ = vertices[b]
        n = math.hypot(x, y)
        conormals.append([round(math.cos(alpha) * x / n, 12), round(math.cos(alpha) * y / n, 12), round(-math.sin(alpha), 12)])
    return {
        "name": "spherical-cap",
        "mesh": {"vertices": vertices, "faces": faces},
        "curves": [{"vertices": boundary, "closed": True, "conormals": conormals}],
        "flow": {"type": "willmore", "time_step": 0.002, "max_steps": 100, "tolerance": 1e-6, "quadrature_level": 1},
        "output": {"format": "glb", "surface": "limit", "level": 3},
    }


if __name__ == "__main__":
    write("hybrid-saddle", hybrid_saddle())
    write("catenoid", catenoid())
    write("spherical-cap", spherical_cap())
