// OBJ in and out (engine/io/obj.h): face forms, relative indices, errors with line numbers,
// and an exact write/read round trip of a hybrid surface.

#include "engine/io/obj.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "engine/core/errors.h"

namespace subflow {
namespace {

/// A small curved hybrid surface: two quads (left) and two triangles (right), with positions
/// that are not short decimals, unit normals and mean curvature.
Tessellation hybrid_tessellation() {
  Tessellation t;
  const double xy[8][2] = {{0, 0}, {1, 0}, {2, 0}, {0, 1}, {1, 1}, {2, 1}, {3, 0.5}, {3, 1.5}};
  t.positions.resize(8, 3);
  t.normals.resize(8, 3);
  t.mean_curvature.resize(8);
  for (int i = 0; i < 8; ++i) {
    const double x = xy[i][0] + i / 7.0, y = xy[i][1] + std::sqrt(2.0) * 1e-3 * i;
    t.positions.row(i) << x, y, 0.1 * x * x - 0.05 * y * y + 1e-17 * i;
    t.normals.row(i) = Eigen::RowVector3d(-0.2 * x, 0.1 * y, 1.0).normalized();
    t.mean_curvature[i] = 0.05 + 0.01 * i;
  }
  t.faces = {Face::quad(0, 1, 4, 3), Face::quad(1, 2, 5, 4), Face::tri(2, 6, 5), Face::tri(5, 6, 7)};
  t.source_vertex = {0, 1, 2, 3, 4, 5, 6, 7};
  return t;
}

/// Expects read_obj(text) to fail with `pointer` and a detail containing each of `parts`.
void expect_error(const std::string& text, const std::vector<std::string>& parts,
                  const std::string& pointer = "/mesh/obj") {
  try {
    (void)read_obj(text, pointer);
    ADD_FAILURE() << "no error for:\n" << text;
  } catch (const InvalidInputError& e) {
    EXPECT_EQ(e.pointer(), pointer);
    for (const std::string& p : parts) EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

TEST(ObjRead, EveryFaceFormAndIgnoredStatements) {
  const std::string text =
      "# a comment\r\n"
      "mtllib scene.mtl\r\n"
      "o thing\r\n"
      "g group\r\n"
      "\r\n"
      "v 0 0 0\r\n"
      "v 1 0 0 1.0\r\n"  // w is ignored
      "v 1 1 0\r\n"
      "v 0 1 0   # trailing comment\r\n"
      "v\t2 0.5 -1e-3\r\n"
      "vt 0 0\r\n"
      "vn 0 0 1\r\n"
      "s off\r\n"
      "usemtl red\r\n"
      "f 1 2 3 4\r\n"
      "f 2/1 5/1 3/1\r\n"
      "f 1//1 2//1 3//1\r\n"
      "f 1/1/1 3/1/1 4/1/1\r\n"
      "f +1 2 3";  // no final newline
  const ControlMesh m = read_obj(text);
  ASSERT_EQ(m.num_vertices(), 5);
  EXPECT_EQ(m.positions(4, 0), 2.0);
  EXPECT_EQ(m.positions(4, 1), 0.5);
  EXPECT_EQ(m.positions(4, 2), -1e-3);
  EXPECT_EQ(m.positions(1, 0), 1.0);
  ASSERT_EQ(m.num_faces(), 5);
  EXPECT_EQ(m.faces[0], Face::quad(0, 1, 2, 3));
  EXPECT_EQ(m.faces[1], Face::tri(1, 4, 2));
  EXPECT_EQ(m.faces[2], Face::tri(0, 1, 2));
  EXPECT_EQ(m.faces[3], Face::tri(0, 2, 3));
  EXPECT_EQ(m.faces[4], Face::tri(0, 1, 2));
  EXPECT_TRUE(m.curves.empty());
  EXPECT_TRUE(m.corners.empty());
}

TEST(ObjRead, NegativeIndicesAreRelativeToVerticesSoFar) {
  const std::string text =
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
      "f -4 -3 -2 -1\n"
      "v 2 0 0\n"
      "f -4 -1/-1 -3//-1\n"    // 2, 5, 3
      "f -5/1/1 2 -3\n";       // mixed absolute and relative: 1, 2, 3
  const ControlMesh m = read_obj(text);
  ASSERT_EQ(m.num_faces(), 3);
  EXPECT_EQ(m.faces[0], Face::quad(0, 1, 2, 3));
  EXPECT_EQ(m.faces[1], Face::tri(1, 4, 2));
  EXPECT_EQ(m.faces[2], Face::tri(0, 1, 2));
}

TEST(ObjRead, NonFiniteCoordinatesAreAccepted) {
  const ControlMesh m = read_obj("v nan inf -inf\nv 1 2 3\nv 4 5 6\nf 1 2 3\n");
  ASSERT_EQ(m.num_vertices(), 3);
  EXPECT_TRUE(std::isnan(m.positions(0, 0)));
  EXPECT_EQ(m.positions(0, 1), INFINITY);
  EXPECT_EQ(m.positions(0, 2), -INFINITY);
}

TEST(ObjRead, EmptyTextGivesEmptyMesh) {
  const ControlMesh m = read_obj("# nothing\n\n");
  EXPECT_EQ(m.num_vertices(), 0);
  EXPECT_EQ(m.num_faces(), 0);
}

const std::string kFourVertices = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";  // lines 1-4

TEST(ObjReadErrors, FaceWithFiveVertices) {
  expect_error(kFourVertices + "v 2 2 0\n\nf 1 2 3 4 5\n",
               {"line 7: face with 5 vertices; only triangles and quads are supported"});
}

TEST(ObjReadErrors, FaceWithTwoVertices) {
  expect_error(kFourVertices + "f 1 2\n", {"line 5: face with 2 vertices"});
}

TEST(ObjReadErrors, BadCoordinate) {
  expect_error("v 0 0 0\nv 1 0x 0\n", {"line 2:", "bad number '0x'"});
  expect_error("v 0 0 0\nv 1 , 0\n", {"line 2:", "bad number ','"});
}

TEST(ObjReadErrors, VertexWithTwoCoordinates) {
  expect_error("v 0 0 0\r\n# c\r\nv 1 0\r\n", {"line 3: vertex with 2 coordinates"});
}

TEST(ObjReadErrors, IndexZero) {
  expect_error(kFourVertices + "f 1 0 3\n", {"line 5:", "index 0"});
}

TEST(ObjReadErrors, IndexOutOfRange) {
  expect_error(kFourVertices + "f 1 2 3\nf 1 2 5\n", {"line 6:", "vertex index 5 is out of range", "4 vertices"});
  expect_error(kFourVertices + "f -1 -2 -5\n", {"line 5:", "relative vertex index -5 is out of range"});
  // Relative indices count only the vertices defined before the face.
  expect_error("v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 1 1 0\n", {"line 3:", "relative vertex index -3"});
}

TEST(ObjReadErrors, BadFaceCorner) {
  expect_error(kFourVertices + "f 1 2 x\n", {"line 5:", "bad face corner 'x'"});
  expect_error(kFourVertices + "f 1 2 3/1/1/1\n", {"line 5:", "bad face corner '3/1/1/1'"});
  expect_error(kFourVertices + "f 1 2 3/a\n", {"line 5:", "bad face corner '3/a'"});
  expect_error(kFourVertices + "f 1 2.5 3\n", {"line 5:", "bad face corner '2.5'"});
}

TEST(ObjReadErrors, PointerIsTheCallers) {
  expect_error("v 0 0\n", {"line 1:"}, "/mesh/custom");
}

TEST(ObjWrite, WritesVerticesNormalsAndFaces) {
  const std::string text = write_obj(hybrid_tessellation());
  EXPECT_EQ(text.rfind('#', 0), 0u) << "header comment first";
  EXPECT_NE(text.find("\nf 1//1 2//2 5//5 4//4\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\nf 3//3 7//7 6//6\n"), std::string::npos) << text;
  std::size_t v = 0, vn = 0, f = 0;
  for (std::size_t pos = 0; pos < text.size();) {
    const std::size_t eol = text.find('\n', pos);
    const std::string line = text.substr(pos, eol - pos);
    v += line.rfind("v ", 0) == 0;
    vn += line.rfind("vn ", 0) == 0;
    f += line.rfind("f ", 0) == 0;
    pos = eol == std::string::npos ? text.size() : eol + 1;
  }
  EXPECT_EQ(v, 8u);
  EXPECT_EQ(vn, 8u);
  EXPECT_EQ(f, 4u);
}

TEST(ObjWrite, RoundTripIsExact) {
  const Tessellation t = hybrid_tessellation();
  const ControlMesh m = read_obj(write_obj(t));
  ASSERT_EQ(m.num_vertices(), t.num_vertices());
  for (int i = 0; i < t.num_vertices(); ++i) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(std::bit_cast<std::uint64_t>(m.positions(i, c)), std::bit_cast<std::uint64_t>(t.positions(i, c)))
          << "vertex " << i << " coordinate " << c;
    }
  }
  EXPECT_EQ(m.faces, t.faces);  // quads stay quads, same order and corners
}

TEST(ObjWrite, WithoutNormalsWritesPlainFaces) {
  Tessellation t = hybrid_tessellation();
  t.normals.resize(0, 3);
  const std::string text = write_obj(t);
  EXPECT_EQ(text.find("vn "), std::string::npos);
  EXPECT_NE(text.find("\nf 1 2 5 4\n"), std::string::npos) << text;
  EXPECT_EQ(read_obj(text).faces, t.faces);
}

TEST(ObjFile, ReadsAFileAndReportsAMissingOne) {
  const std::filesystem::path dir = std::filesystem::path(SUBFLOW_BINARY_DIR) / "test-output";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "obj_test_hybrid.obj").string();
  {
    std::ofstream out(path, std::ios::binary);
    out << write_obj(hybrid_tessellation());
  }
  EXPECT_EQ(read_obj_file(path).faces, hybrid_tessellation().faces);
  EXPECT_THROW((void)read_obj_file((dir / "does-not-exist.obj").string()), std::runtime_error);
}

}  // namespace
}  // namespace subflow
