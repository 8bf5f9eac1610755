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


if __name__ == "__main__":
    write("hybrid-saddle", hybrid_saddle())
