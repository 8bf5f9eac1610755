#pragma once
// Hybrid sheets with the patch counts of the seed's Table 5, for timing at equal sizes.
// A sheet of nx by ny cells over [0, nx/ny] x [0, 1]: the first quad_columns columns are quads,
// the others split into two triangles; a gentle height field keeps it non-planar.

#include <cmath>
#include <string>

#include "engine/mesh/control_mesh.h"

namespace subflow::bench {

struct SeedSize {
  const char* figure;
  int triangles, quads;  // the seed's counts
  int nx, ny, quad_columns;
  // The sheet's own counts.
  constexpr int sheet_triangles() const { return 2 * (nx - quad_columns) * ny; }
  constexpr int sheet_quads() const { return quad_columns * ny; }
};

// Table 5 counts: Fig. 8 3072 tri / 5120 quad, Fig. 9 1408 / 2048, Fig. 1 1088 / 3096,
// Fig. 6 2990 / 1449, Fig. 7 24960 / 10880. Columns chosen to give exactly those counts; Fig. 1's
// do not factor into a sheet of reasonable width (exact needs 8 rows of 455 cells), so its sheet
// has 40 quads fewer.
inline constexpr SeedSize kFig8{"fig8", 3072, 5120, 104, 64, 80};
inline constexpr SeedSize kFig9{"fig9", 1408, 2048, 86, 32, 64};
inline constexpr SeedSize kFig1{"fig1", 1088, 3096, 225, 16, 191};  // 1088 tri, 3056 quads
inline constexpr SeedSize kFig6{"fig6", 2990, 1449, 128, 23, 63};
inline constexpr SeedSize kFig7{"fig7", 24960, 10880, 146, 160, 68};

constexpr bool exact(const SeedSize& s) { return s.sheet_triangles() == s.triangles && s.sheet_quads() == s.quads; }
static_assert(exact(kFig8) && exact(kFig9) && exact(kFig6) && exact(kFig7));
static_assert(kFig1.sheet_triangles() == kFig1.triangles && kFig1.sheet_quads() == kFig1.quads - 40);

inline ControlMesh seed_sheet(const SeedSize& s) {
  ControlMesh m;
  const int nx = s.nx, ny = s.ny;
  m.positions.resize((nx + 1) * (ny + 1), 3);
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const double x = static_cast<double>(i) / ny, y = static_cast<double>(j) / ny;
      m.positions.row(j * (nx + 1) + i) << x, y, 0.1 * std::sin(3 * x) * std::cos(2 * y);
    }
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 2, d = a + nx + 1;
      if (i < s.quad_columns) m.faces.push_back(Face::quad(a, b, c, d));
      else {
        m.faces.push_back(Face::tri(a, b, c));
        m.faces.push_back(Face::tri(a, c, d));
      }
    }
  return m;
}

}  // namespace subflow::bench
