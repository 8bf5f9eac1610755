#pragma once
// A fan of faces around one interior vertex, for testing vertex rules at any configuration:
// vertex 0 at the centre, spokes 1..n on a circle, one extra outer corner per quad.

#include <cmath>
#include <numbers>
#include <string>

#include "engine/mesh/control_mesh.h"

namespace subflow::test {

/// `pattern` lists the faces counter-clockwise: 'q' quad, 't' triangle (e.g. "qqttt").
inline ControlMesh fan(const std::string& pattern, double wobble = 0.0) {
  const int n = static_cast<int>(pattern.size());
  int quads = 0;
  for (char c : pattern) quads += c == 'q';
  ControlMesh m;
  m.positions.resize(1 + n + quads, 3);
  m.positions.row(0) << 0.01, -0.02, 0.3;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * std::numbers::pi * i / n;
    m.positions.row(1 + i) << std::cos(a), std::sin(a), wobble * std::sin(3 * a + 1);
  }
  int d = 1 + n;
  for (int i = 0; i < n; ++i) {
    const int a = 1 + i, b = 1 + (i + 1) % n;
    if (pattern[i] == 'q') {
      const double ang = 2 * std::numbers::pi * (i + 0.5) / n;
      m.positions.row(d) << 1.5 * std::cos(ang), 1.5 * std::sin(ang), wobble * std::cos(2 * ang);
      m.faces.push_back(Face::quad(0, a, d++, b));
    } else {
      m.faces.push_back(Face::tri(0, a, b));
    }
  }
  return m;
}

}  // namespace subflow::test
