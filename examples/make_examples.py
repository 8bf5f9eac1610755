#!/usr/bin/env python3
"""Writes the example jobs of examples/ (each a job a user can post as is, API.md).

Run from anywhere: python3 examples/make_examples.py [OUT_DIR] (default: this folder). The
files are committed; rerun after changing a generator here. Standard library only;
deterministic (the one random mesh uses a fixed seed). Besides the three small checks
(saddle, catenoid, spherical cap) it builds the seed's design examples (§5): the tri-pipe
junction under three G1 conditions (Fig. 10), a pavilion (Fig. 9) and a roof (Fig. 8) by mean
curvature flow, and a mechanical part with a random tri/quad mix and noise (Figs. 1, 6, 7) by
Willmore flow. examples/README.md lists what each run gives.
"""
import json
import math
import random
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = sys.argv[1] if len(sys.argv) > 1 else HERE


def write(name, job):
    path = os.path.join(OUT, name + ".json")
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


# ---------------------------------------------------------------------------------------------
# Shared tools for the seed's design examples (seed §5: Figs. 1, 6-10).

def lerp(a, b, t):
    return [a[i] + (b[i] - a[i]) * t for i in range(3)]


def add(a, b):
    return [a[i] + b[i] for i in range(3)]


def sub(a, b):
    return [a[i] - b[i] for i in range(3)]


def scale(a, s):
    return [c * s for c in a]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def dot(a, b):
    return sum(a[i] * b[i] for i in range(3))


def unit(a):
    n = math.sqrt(dot(a, a))
    return [c / n for c in a]


class Mesh:
    """A control mesh under construction: vertices merged by position (so patches built
    separately share their common edges), faces as lists of 3 or 4 vertex ids."""

    def __init__(self):
        self.vertices, self.faces, self._ids = [], [], {}

    def vid(self, p, tol=1e-7):
        """The id of the vertex at p (within tol in every coordinate), added if there is none."""
        cell = tuple(math.floor(c / tol) for c in p)
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for dz in (-1, 0, 1):
                    for i in self._ids.get((cell[0] + dx, cell[1] + dy, cell[2] + dz), ()):
                        if max(abs(a - b) for a, b in zip(self.vertices[i], p)) < tol:
                            return i
        self._ids.setdefault(cell, []).append(len(self.vertices))
        self.vertices.append(list(p))
        return len(self.vertices) - 1

    def face(self, ids):
        assert len(set(ids)) == len(ids), ids
        self.faces.append(list(ids))

    def normal(self, f):
        p = [self.vertices[i] for i in f]
        if len(p) == 3:
            return cross(sub(p[1], p[0]), sub(p[2], p[0]))
        return cross(sub(p[2], p[0]), sub(p[3], p[1]))

    def centroid(self, f):
        return scale([sum(self.vertices[i][c] for i in f) for c in range(3)], 1 / len(f))

    def orient(self, outward, sharp=()):
        """Makes the faces consistently oriented (propagated across shared edges) and turns each
        connected component so that most faces agree with outward(centroid)."""
        edge_faces = {}
        for fi, f in enumerate(self.faces):
            for k in range(len(f)):
                edge_faces.setdefault(frozenset((f[k], f[(k + 1) % len(f)])), []).append(fi)

        def directed(f, a, b):
            return any(f[k] == a and f[(k + 1) % len(f)] == b for k in range(len(f)))

        done = [False] * len(self.faces)
        for seed in range(len(self.faces)):
            if done[seed]:
                continue
            done[seed], component, stack = True, [seed], [seed]
            while stack:
                fi = stack.pop()
                f = self.faces[fi]
                for k in range(len(f)):
                    a, b = f[k], f[(k + 1) % len(f)]
                    for g in edge_faces[frozenset((a, b))]:
                        if done[g]:
                            continue
                        if directed(self.faces[g], a, b):
                            self.faces[g].reverse()
                        done[g] = True
                        component.append(g)
                        stack.append(g)
            votes = sum(1 if dot(self.normal(self.faces[fi]), outward(self.centroid(self.faces[fi]))) > 0 else -1
                        for fi in component)
            if votes < 0:
                for fi in component:
                    self.faces[fi].reverse()
        self.check(sharp)

    def check(self, sharp=()):
        """Edge-manifold, consistently oriented, no face folded against its neighbour across an
        edge that is not in `sharp` (pairs of vertex ids: the inner curves' edges may fold)."""
        sharp = {frozenset(e) for e in sharp}
        seen = {}
        for fi, f in enumerate(self.faces):
            for k in range(len(f)):
                e = (f[k], f[(k + 1) % len(f)])
                assert e not in seen, "edge %s used twice in one direction (faces %d, %d)" % (e, seen[e], fi)
                seen[e] = fi
        for (a, b), fi in seen.items():
            if (b, a) in seen and frozenset((a, b)) not in sharp:
                n1, n2 = unit(self.normal(self.faces[fi])), unit(self.normal(self.faces[seen[(b, a)]]))
                assert dot(n1, n2) > -0.5, "faces %d and %d fold over at edge %d-%d" % (fi, seen[(b, a)], a, b)

    def left_face(self, a, b):
        """The face that contains the directed edge a -> b (the left side of a curve), or None."""
        for fi, f in enumerate(self.faces):
            if any(f[k] == a and f[(k + 1) % len(f)] == b for k in range(len(f))):
                return fi
        return None

    def json(self):
        return {"vertices": [[round(c, 12) + 0.0 for c in p] for p in self.vertices], "faces": self.faces}


def curve_edges(curves):
    """The mesh edges of the given curves, as vertex pairs."""
    edges = []
    for c in curves:
        v = c["vertices"]
        edges += [(v[i], v[i + 1]) for i in range(len(v) - 1)]
        if c.get("closed"):
            edges.append((v[-1], v[0]))
    return edges


def fixed_vertices(curves):
    return {v for c in curves for v in c["vertices"]}


def boundary_vertices(mesh):
    count = {}
    for f in mesh.faces:
        for k in range(len(f)):
            e = frozenset((f[k], f[(k + 1) % len(f)]))
            count[e] = count.get(e, 0) + 1
    return {v for e, c in count.items() if c == 1 for v in e}


def neighbours(mesh):
    nb = [set() for _ in mesh.vertices]
    for f in mesh.faces:
        for k in range(len(f)):
            a, b = f[k], f[(k + 1) % len(f)]
            nb[a].add(b)
            nb[b].add(a)
    return nb


def vec(v):
    return [round(c, 12) + 0.0 for c in v]


def job(name, mesh, curves, corners, flow):
    return {
        "name": name,
        "mesh": mesh.json(),
        "curves": curves,
        "corners": sorted(corners),
        "flow": flow,
        "output": {"format": "glb", "surface": "limit", "level": 3},
    }


# ---------------------------------------------------------------------------------------------
# Fig. 10: the tri-pipe junction and its three G1 boundary conditions.

TRI_PIPE_VARIANTS = ("zero", "tangent", "tilted")


def tri_pipe(variant, m=6, along=2, r=0.5, L=0.5, tilt_degrees=25.0, rho_f=0.8, h_f=0.8):
    """The seed's Fig. 10: three pipe ends (circles of radius r, centres at distance L from the
    junction's centre, axes 120 degrees apart in the plane z = 0) spanned by one surface with
    three boundary loops. The coarse initial construction is a triangular prism (corners at
    radius rho_f * r, top and bottom at z = +-h_f * r) whose top and bottom are triangle grids
    (yellow) and whose three open sides are each joined by a short tube of quads (grey) that
    blends from the side's rectangle to its pipe-end circle; the cells are of about one size,
    4m around a pipe.

    The pipe-end circles carry the G1 boundary condition of Fig. 10(b)-(d):
    - zero:    no co-normals (the Navier condition H = 0: the Willmore flow ends at the minimal
               surface spanning the three circles, a junction with a waist);
    - tangent: co-normals along the pipe axis, pointing away from the junction, so the surface
               joins cylindrical pipes G1;
    - tilted:  that co-normal turned by tilt_degrees toward the pipe axis (cos a * axis -
               sin a * radial), so the surface narrows into each pipe end: a bulging junction.

    The pipe ends are close (L = r) because a minimal surface spanning the three circles exists
    only then: at L = 1.2 r and beyond, mean curvature flow pinches it into three discs.
    Regularisation every step keeps the control points from sliding into the strip along the
    pipe ends: without it the tangent run degrades after 50 steps and diverges at 80, and the
    tilted one diverges within 20 (README, "Known limits")."""
    assert variant in TRI_PIPE_VARIANTS
    n_around = 4 * m
    ring_scale = 1 / bspline_mean_radius(n_around)
    rho, h = rho_f * r, h_f * r  # prism corners at radius rho, top and bottom at z = +-h
    axis, side, top, bottom = [], [], [], []
    for k in range(3):
        phi = math.radians(90 + 120 * k)
        axis.append([math.cos(phi), math.sin(phi), 0.0])
        side.append([-math.sin(phi), math.cos(phi), 0.0])  # z x axis: toward pipe k + 1
        c = math.radians(90 + 120 * k + 60)  # prism corner k lies between pipes k and k + 1
        top.append([rho * math.cos(c), rho * math.sin(c), h])
        bottom.append([rho * math.cos(c), rho * math.sin(c), -h])
    mesh = Mesh()
    # Top and bottom: triangle grids on the prism's triangles.
    for tri in (top, bottom):
        tri_grid(mesh, lambda b0, b1, b2, tri=tri: [b0 * tri[0][i] + b1 * tri[1][i] + b2 * tri[2][i] for i in range(3)], m)
    curves = []
    Z = [0.0, 0.0, 1.0]
    for k in range(3):
        km = (k - 1) % 3
        # The open side k of the prism as a ring of 4m points, angle theta from -45 degrees
        # around the pipe axis (theta = 0 toward pipe k + 1, 90 degrees up).
        hole = []
        for a, b in ((bottom[k], top[k]), (top[k], top[km]), (top[km], bottom[km]), (bottom[km], bottom[k])):
            hole += [lerp(a, b, i / m) for i in range(m)]
        rings = []
        for j in range(along + 1):
            t = j / along
            ring = []
            for i in range(n_around):
                theta = -math.pi / 4 + 2 * math.pi * i / n_around
                radial = add(scale(side[k], math.cos(theta)), scale(Z, math.sin(theta)))
                circle = add(scale(axis[k], L), scale(radial, r * ring_scale))
                ring.append(mesh.vid(lerp(hole[i], circle, t)))
            rings.append(ring)
        for j in range(along):
            for i in range(n_around):
                i2 = (i + 1) % n_around
                mesh.face([rings[j][i], rings[j][i2], rings[j + 1][i2], rings[j + 1][i]])
        end = rings[along]
        curve = {"vertices": end, "closed": True}
        if variant != "zero":
            a = math.radians(tilt_degrees if variant == "tilted" else 0.0)
            conormals = []
            for v in end:
                radial = unit(sub(mesh.vertices[v], scale(axis[k], L)))
                conormals.append(vec(sub(scale(axis[k], math.cos(a)), scale(radial, math.sin(a)))))
            curve["conormals"] = conormals
        curves.append(curve)

    def outward(p):  # away from the pipe axis nearest to p (or vertically on the prism faces)
        best = max(range(3), key=lambda k: dot(p, axis[k]))
        q = sub(p, scale(axis[best], dot(p, axis[best])))
        return q if dot(p, axis[best]) > 0.5 * rho else [0.0, 0.0, p[2]]

    mesh.orient(outward)
    # The tangential relaxation keeps the cell strip along the pipe ends from collapsing (the
    # seed's regularisation did it before, with more bias); without either the tilted variant
    # diverges near step 20. At 0.05 the tangent variant still diverges; 0.2 runs all three.
    flow = {"type": "willmore", "time_step": 0.001, "max_steps": 200, "tolerance": 0.02, "quadrature_level": 1,
            "tangential_relaxation": 0.2}
    return job("tri-pipe-" + variant, mesh, curves, [], flow)


# ---------------------------------------------------------------------------------------------
# Fig. 9: an outdoor pavilion of four minimal surfaces (mean curvature flow).

def tri_grid(mesh, corner, n):
    """A triangle grid with n segments per side on the curved triangle corner(b0, b1, b2)
    (barycentric coordinates in multiples of 1/n); returns the vertex ids by (i, j), i along
    b1, j along b2."""
    ids = {}
    for i in range(n + 1):
        for j in range(n + 1 - i):
            ids[i, j] = mesh.vid(corner((n - i - j) / n, i / n, j / n))
    for i in range(n):
        for j in range(n - i):
            mesh.face([ids[i, j], ids[i + 1, j], ids[i, j + 1]])
            if i + j <= n - 2:
                mesh.face([ids[i + 1, j], ids[i + 1, j + 1], ids[i, j + 1]])
    return ids


def quad_split_grid(mesh, corner, n):
    """The curved triangle corner(b0, b1, b2) split into three quads at its centroid and edge
    midpoints, each an n x n grid of quads (2n segments per side)."""
    third = 1 / 3
    for c in range(3):
        # Quad corner c -> midpoint (c, c+1) -> centroid -> midpoint (c, c-1), bilinear in
        # barycentric coordinates.
        P = [[0.0] * 3 for _ in range(4)]
        P[0][c] = 1.0
        P[1][c] = P[1][(c + 1) % 3] = 0.5
        P[2] = [third] * 3
        P[3][c] = P[3][(c + 2) % 3] = 0.5
        ids = {}
        for i in range(n + 1):
            for j in range(n + 1):
                s, t = i / n, j / n
                b = [(1 - s) * (1 - t) * P[0][k] + s * (1 - t) * P[1][k] + s * t * P[2][k] + (1 - s) * t * P[3][k]
                     for k in range(3)]
                ids[i, j] = mesh.vid(corner(*b))
        for i in range(n):
            for j in range(n):
                mesh.face([ids[i, j], ids[i + 1, j], ids[i + 1, j + 1], ids[i, j + 1]])


def side_vertex_patch(apex, left, right, base):
    """A point map of the curved triangle with corner apex (b0 = 1), corner left(1) = base(0)
    (b1 = 1) and corner right(1) = base(1) (b2 = 1): sides left(s) from apex to the left corner,
    right(s) from apex to the right corner, base(t) between the corners. Interpolates all three
    sides (a ruled blend between the two sides from the apex, corrected toward the base)."""
    def corner(b0, b1, b2):
        s = b1 + b2  # 0 at the apex, 1 on the base
        if s < 1e-12:
            return list(apex)
        t = b2 / s
        L, R = left(s), right(s)
        ruled = lerp(L, R, t)
        chord = lerp(left(1.0), right(1.0), t)
        return add(ruled, scale(sub(base(t), chord), s))
    return corner


def pavilion(n=8, half=2.0, apex_height=2.2, arch_height=1.3, arch_inset=0.35, rib_bulge=0.25, bubble=0.5):
    """Four saddle-shaped canopies (the seed's Fig. 9): a square plan of half-width `half` with
    the surface anchored at the four ground corners, four arches (the outer boundary) rising
    between them and bowed inward in plan, and four ribs (inner sharp feature curves) from the
    corners up to an apex over the centre. Each canopy spans two ribs and an arch; mean
    curvature flow makes each a minimal surface. Canopies 0 and 2 are triangle grids (yellow),
    1 and 3 three quad grids each (grey); the initial construction is the ruled blend of the
    three curves inflated by a bubble (so it starts well away from minimal)."""
    corners = [[half if k in (0, 3) else -half, half if k in (0, 1) else -half, 0.0] for k in range(4)]
    apex = [0.0, 0.0, apex_height]

    def rib(k):
        def f(s):  # apex (s = 0) to ground corner k (s = 1), bowed up
            p = lerp(apex, corners[k], s)
            p[2] += rib_bulge * math.sin(math.pi * s)
            return p
        return f

    def arch(k):
        a, b = corners[k], corners[(k + 1) % 4]
        mid = scale(add(a, b), 0.5)
        inward = scale(unit([-mid[0], -mid[1], 0.0]), arch_inset)

        def f(t):  # corner k (t = 0) to corner k + 1 (t = 1)
            p = lerp(a, b, t)
            w = math.sin(math.pi * t)
            return [p[0] + inward[0] * w, p[1] + inward[1] * w, arch_height * w]
        return f

    mesh = Mesh()
    for k in range(4):
        patch = side_vertex_patch(apex, rib(k), rib((k + 1) % 4), arch(k))

        def corner(b0, b1, b2, patch=patch):
            p = patch(b0, b1, b2)
            p[2] += bubble * 27 * b0 * b1 * b2
            return p
        if k % 2 == 0:
            tri_grid(mesh, corner, 2 * n)
        else:
            quad_split_grid(mesh, corner, n)
    # Curves: the four ribs (apex to corner) and the closed outer boundary of four arches.
    curves = []
    for k in range(4):
        curves.append({"vertices": [mesh.vid(rib(k)(i / (2 * n))) for i in range(2 * n + 1)]})
    mesh.orient(lambda p: [p[0], p[1], p[2] + 1.0], curve_edges(curves))
    boundary = []
    for k in range(4):
        boundary += [mesh.vid(arch(k)(i / (2 * n))) for i in range(2 * n)]
    curves.append({"vertices": boundary, "closed": True})
    corner_ids = [mesh.vid(apex)] + [mesh.vid(c) for c in corners]
    flow = {"type": "mean_curvature", "time_step": 0.5, "max_steps": 200, "tolerance": 1e-6, "quadrature_level": 1}
    return job("pavilion", mesh, curves, corner_ids, flow)


# ---------------------------------------------------------------------------------------------
# Fig. 8: a hip roof with upturned eaves (mean curvature flow).

def coons(bottom, top, left, right):
    """Bilinearly blended Coons patch of four curves over [0, 1]^2: bottom(u), top(u) at v = 0, 1
    and left(v), right(v) at u = 0, 1 (with matching corners)."""
    def f(u, v):
        p = add(lerp(bottom(u), top(u), v), add(scale(sub(left(v), lerp(bottom(0), top(0), v)), 1 - u),
                                               scale(sub(right(v), lerp(bottom(1), top(1), v)), u)))
        return p
    return f


def roof(nu=24, nv=12, A=2.2, B=1.4, ridge_height=1.7, lift=0.7, flare=0.35, hip_sag=0.2, ridge_lift=0.1, bubble=0.6):
    """A Chinese hip roof (the seed's Fig. 8, Yueyanglou) over the plan [-A, A] x [-B, B]: the
    eaves (the outer boundary, one closed curve with four corners) run level in the middle and
    sweep up by `lift` and out by `flare` at the corners; a ridge at height ridge_height
    (slightly raised at its ends) and four hips from its ends down to the eave corners are
    inner sharp feature curves. The front and back slopes are Coons patches of quads (grey),
    the two hip ends triangle grids (yellow); mean curvature flow makes each of the four slopes a
    minimal surface. The initial construction is inflated by a bubble of height `bubble` on
    every slope, so that the flow has work to do (the seed's Table 4 starts 50 % above minimal)."""
    R = A - B  # ridge half-length (45-degree hips in plan)

    def eave_x(t, sign):  # front (sign -1) or back (sign +1) eave, t from x = -A to x = +A
        c = 2 * t - 1
        w = c ** 4
        return [c * (A + flare * w), sign * (B + flare * w), lift * abs(c) ** 3]

    def eave_y(t, sign):  # right (sign +1) or left (sign -1) end eave, t from y = -B to y = +B
        c = 2 * t - 1
        w = c ** 4
        return [sign * (A + flare * w), c * (B + flare * w), lift * abs(c) ** 3]

    ridge_end = {s: [s * R, 0.0, ridge_height + ridge_lift] for s in (-1, 1)}

    def ridge(u):
        c = 2 * u - 1
        return [c * R, 0.0, ridge_height + ridge_lift * c ** 4]

    def hip(sx, sy):  # from ridge end sx (s = 0) to eave corner (sx, sy) (s = 1), sagging
        end = [sx * (A + flare), sy * (B + flare), lift]

        def f(s):
            p = lerp(ridge_end[sx], end, s)
            p[2] -= hip_sag * math.sin(math.pi * s)
            return p
        return f

    mesh = Mesh()
    for sy in (-1, 1):  # front (y < 0) and back (y > 0) slopes: v from the eave up to the ridge
        patch = coons(lambda u, sy=sy: eave_x(u, sy), ridge,
                      lambda v, sy=sy: hip(-1, sy)(1 - v), lambda v, sy=sy: hip(1, sy)(1 - v))
        def point(u, v, patch=patch):
            p = patch(u, v)
            p[2] += bubble * 16 * u * (1 - u) * v * (1 - v)
            return p
        ids = {(i, j): mesh.vid(point(i / nu, j / nv)) for i in range(nu + 1) for j in range(nv + 1)}
        for i in range(nu):
            for j in range(nv):
                mesh.face([ids[i, j], ids[i + 1, j], ids[i + 1, j + 1], ids[i, j + 1]])
    for sx in (-1, 1):  # hip ends: triangles from the ridge end down to the end eave
        patch = side_vertex_patch(ridge_end[sx], hip(sx, -1), hip(sx, 1), lambda t, sx=sx: eave_y(t, sx))

        def corner(b0, b1, b2, patch=patch):
            p = patch(b0, b1, b2)
            p[2] += bubble * 27 * b0 * b1 * b2
            return p
        tri_grid(mesh, corner, nv)
    curves = [{"vertices": [mesh.vid(ridge(i / nu)) for i in range(nu + 1)]}]
    for sx in (-1, 1):
        for sy in (-1, 1):
            curves.append({"vertices": [mesh.vid(hip(sx, sy)(j / nv)) for j in range(nv + 1)]})
    mesh.orient(lambda p: [0.0, 0.0, 1.0], curve_edges(curves))
    # The eaves, counter-clockwise seen from above: front, right end, back, left end.
    eave = [mesh.vid(eave_x(i / nu, -1)) for i in range(nu)]
    eave += [mesh.vid(eave_y(j / nv, 1)) for j in range(nv)]
    eave += [mesh.vid(eave_x(1 - i / nu, 1)) for i in range(nu)]
    eave += [mesh.vid(eave_y(1 - j / nv, -1)) for j in range(nv)]
    curves.append({"vertices": eave, "closed": True})
    corner_ids = [mesh.vid(ridge_end[s]) for s in (-1, 1)] + [mesh.vid(hip(sx, sy)(1.0)) for sx in (-1, 1) for sy in (-1, 1)]
    flow = {"type": "mean_curvature", "time_step": 0.5, "max_steps": 200, "tolerance": 1e-6, "quadrature_level": 1}
    return job("roof", mesh, curves, corner_ids, flow)


# ---------------------------------------------------------------------------------------------
# Figs. 1, 6, 7: a mechanical part from sharp feature curves and co-normals (Willmore flow).

def square_ring(m):
    """4m points on the boundary of [-1, 1]^2, counter-clockwise from the corner (-1, -1)."""
    corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
    pts = []
    for s in range(4):
        (x0, y0), (x1, y1) = corners[s], corners[(s + 1) % 4]
        pts += [(x0 + (x1 - x0) * i / m, y0 + (y1 - y0) * i / m) for i in range(m)]
    return pts


def split_quads(mesh, rng, fraction):
    """Turns a random `fraction` of the quads into two triangles (random diagonal): the seed's
    "randomly distributed tri-quad polygons" (Fig. 6)."""
    faces = []
    for f in mesh.faces:
        if len(f) == 4 and rng.random() < fraction:
            if rng.random() < 0.5:
                faces += [[f[0], f[1], f[2]], [f[0], f[2], f[3]]]
            else:
                faces += [[f[0], f[1], f[3]], [f[1], f[2], f[3]]]
        else:
            faces.append(f)
    mesh.faces = faces


def mechanical_part(m=5, rings=4, cap_rings=2, bosses=((-1.0, 0.45, 0.6), (1.0, 0.35, 0.4)), outline_power=4.0,
                    tri_fraction=0.4, noise=0.2, seed=2014):
    """A base plate with two cylindrical bosses (the seed's mechanical parts, Figs. 1, 6, 7): the
    plate's rounded-rectangle outline (4 x 2, the outer boundary) and the bosses' top circles
    (inner sharp feature curves; each boss is (centre x, radius, height)) carry co-normals:
    - on the outline, horizontal and outward: the surface leaves the plate's plane tangentially
      (a fillet);
    - on each top circle, for the blend surface outside it, vertical (up): the boss wall arrives
      vertically at its rim; for the cap inside it, horizontal and outward: a flat top, so the
      rim is a sharp 90-degree edge.
    The initial construction is coarse on purpose: the blend is a linear ramp (a cone) from each
    rim to the outline, the caps are flat, a random 40 % of the quads are split into triangles
    (the seed's random tri/quad mix) and every free control point gets uniform noise of
    `noise` times its shortest edge. The Willmore flow smooths it into a boss-and-fillet part."""
    rng = random.Random(seed)
    n = 4 * m
    ring_scale = 1 / bspline_mean_radius(n)
    mesh = Mesh()
    square = square_ring(m)
    circle_ids = []
    heights = {}
    for cx, radius, height in bosses:
        def outline(u, v, cx=cx):  # the square boundary rounded on the block's outer side
            if u * cx > 0:
                k = (abs(u) ** outline_power + abs(v) ** outline_power) ** (1 / outline_power)
                u, v = u / k, v / k
            return [cx + u, v, 0.0]
        # The rim: n control points evenly around (the square's corners at -135, -45, 45, 135
        # degrees), scaled so that the limit B-spline has mean radius `radius`.
        circle = []
        for i in range(n):
            a = -0.75 * math.pi + 2 * math.pi * i / n
            circle.append([cx + radius * ring_scale * math.cos(a), radius * ring_scale * math.sin(a), height])
        # The blend: rings from the rim circle (ring 0) out to the outline (ring `rings`).
        grid = [[mesh.vid(lerp(circle[i], outline(*square[i]), j / rings)) for i in range(n)] for j in range(rings + 1)]
        for j in range(rings):
            for i in range(n):
                i2 = (i + 1) % n
                mesh.face([grid[j][i], grid[j][i2], grid[j + 1][i2], grid[j + 1][i]])
        circle_ids.append(grid[0])
        # The cap: an O-grid, a central m x m quad grid (half the radius) and rings out to the rim.
        inner = 0.5 * radius / math.sqrt(2)
        centre = {(i, j): mesh.vid([cx + inner * (2 * i / m - 1), inner * (2 * j / m - 1), height])
                  for i in range(m + 1) for j in range(m + 1)}
        for i in range(m):
            for j in range(m):
                mesh.face([centre[i, j], centre[i + 1, j], centre[i + 1, j + 1], centre[i, j + 1]])
        cap = [[mesh.vid([cx + inner * u, inner * v, height]) for (u, v) in square]]
        for j in range(1, cap_rings + 1):
            cap.append([grid[0][i] if j == cap_rings else mesh.vid(lerp(mesh.vertices[cap[0][i]], circle[i], j / cap_rings))
                        for i in range(n)])
        for j in range(cap_rings):
            for i in range(n):
                i2 = (i + 1) % n
                mesh.face([cap[j][i], cap[j][i2], cap[j + 1][i2], cap[j + 1][i]])
        for row in cap[:-1]:
            for v in row:
                heights[v] = height
        for v in centre.values():
            heights[v] = height
    mesh.orient(lambda p: [0.0, 0.0, 1.0])
    split_quads(mesh, rng, tri_fraction)
    mesh.check()
    # The outline as one closed curve, counter-clockwise seen from above.
    boundary = boundary_vertices(mesh)
    rims = {v for ids in circle_ids for v in ids}
    outline_ids = order_loop(mesh, [v for v in boundary if v not in rims])
    curves = []
    conormals = []
    for k, v in enumerate(outline_ids):
        a, b = mesh.vertices[outline_ids[k - 1]], mesh.vertices[outline_ids[(k + 1) % len(outline_ids)]]
        t = unit(sub(b, a))
        conormals.append(vec([t[1], -t[0], 0.0]))  # right of a counter-clockwise loop: outward
    curves.append({"vertices": outline_ids, "closed": True, "conormals": conormals})
    for (cx, radius, height), ids in zip(bosses, circle_ids):
        outward = [vec(unit([mesh.vertices[v][0] - cx, mesh.vertices[v][1], 0.0])) for v in ids]
        up = [[0.0, 0.0, 1.0] for _ in ids]
        # ids run counter-clockwise seen from above; the piece on the left of the directed
        # curve is the one whose face contains the directed edge ids[0] -> ids[1].
        left = mesh.left_face(ids[0], ids[1])
        cap_on_left = heights.get(next(v for v in mesh.faces[left] if v not in ids), None) is not None
        curve = {"vertices": ids, "closed": True}
        curve["conormals"], curve["conormals_right"] = (outward, up) if cap_on_left else (up, outward)
        curves.append(curve)
    # Noise on every free control point (not on a curve).
    fixed = fixed_vertices(curves)
    nb = neighbours(mesh)
    for v in range(len(mesh.vertices)):
        if v in fixed:
            continue
        h = min(math.dist(mesh.vertices[v], mesh.vertices[u]) for u in nb[v])
        mesh.vertices[v] = [c + noise * h * (2 * rng.random() - 1) for c in mesh.vertices[v]]
    mesh.check()
    # The energy rule (relative decrease of W per unit time below 0.1) ends the run in 66 steps
    # at W = 2.04; the flow keeps its velocity normal, so the strip of cells along the outline
    # no longer slides into the curves (README).
    flow = {"type": "willmore", "time_step": 0.002, "max_steps": 200, "tolerance": 0.1, "quadrature_level": 1}
    return job("mechanical-part", mesh, curves, [], flow)


def order_loop(mesh, vertices):
    """The given boundary vertices as one loop, counter-clockwise seen from above (following
    the boundary edges of the consistently oriented faces, which run counter-clockwise)."""
    vs = set(vertices)
    nxt = {}
    count = {}
    for f in mesh.faces:
        for k in range(len(f)):
            e = frozenset((f[k], f[(k + 1) % len(f)]))
            count[e] = count.get(e, 0) + 1
    for f in mesh.faces:
        for k in range(len(f)):
            a, b = f[k], f[(k + 1) % len(f)]
            if a in vs and b in vs and count[frozenset((a, b))] == 1:
                nxt[a] = b
    start = min(vs)
    loop = [start]
    while nxt[loop[-1]] != start:
        loop.append(nxt[loop[-1]])
    assert len(loop) == len(vs), (len(loop), len(vs))
    return loop


if __name__ == "__main__":
    write("hybrid-saddle", hybrid_saddle())
    write("catenoid", catenoid())
    write("spherical-cap", spherical_cap())
    for variant in TRI_PIPE_VARIANTS:
        write("tri-pipe-" + variant, tri_pipe(variant))
    write("pavilion", pavilion())
    write("roof", roof())
    write("mechanical-part", mechanical_part())
