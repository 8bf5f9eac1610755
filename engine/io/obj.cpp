#include "engine/io/obj.h"

#include <array>
#include <charconv>
#include <stdexcept>
#include <vector>

#include "engine/core/errors.h"
#include "engine/io/read_file.h"

namespace subflow {
namespace {

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\v' || c == '\f' || c == '\r'; }

/// Whitespace-separated tokens of one line (comment already removed).
std::vector<std::string_view> tokens(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_blank(line[i])) ++i;
    std::size_t j = i;
    while (j < line.size() && !is_blank(line[j])) ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

std::string at_line(std::size_t line) { return "line " + std::to_string(line) + ": "; }

/// The whole token as a double ("inf" and "nan" included), or nothing.
bool parse_double(std::string_view s, double& out) {
  // std::from_chars rejects a leading '+', which OBJ writers sometimes emit.
  if (s.size() > 1 && s[0] == '+' && s[1] != '-' && s[1] != '+') s.remove_prefix(1);
  if (s.empty()) return false;
  auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && end == s.data() + s.size();
}

bool parse_int(std::string_view s, long long& out) {
  if (s.size() > 1 && s[0] == '+' && s[1] != '-' && s[1] != '+') s.remove_prefix(1);
  if (s.empty()) return false;
  auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && end == s.data() + s.size();
}

/// A face corner as read: the raw vertex index and where it came from, resolved once the
/// whole file is known (positive indices may refer to vertices defined further down).
struct PendingFace {
  std::array<long long, 4> index{};
  int size = 0;
  std::size_t line = 0;
};

void append_double(std::string& out, double x) {
  char buf[32];
  // Shortest representation that round-trips (C++17 [charconv]): exact on re-reading.
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, x);
  (void)ec;  // 32 characters always suffice for a double
  out.append(buf, end);
}

void append_int(std::string& out, long long i) {
  char buf[24];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, i);
  (void)ec;
  out.append(buf, end);
}

}  // namespace

ControlMesh read_obj(std::string_view text, const std::string& pointer) {
  std::vector<double> coords;  // x, y, z per vertex
  std::vector<PendingFace> pending;

  std::size_t line_no = 0;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    std::string_view line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;

    if (std::size_t hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    const auto tok = tokens(line);
    if (tok.empty()) continue;

    if (tok[0] == "v") {
      if (tok.size() < 4) {
        throw InvalidInputError(pointer, at_line(line_no) + "vertex with " + std::to_string(tok.size() - 1) +
                                             " coordinates; at least 3 are needed");
      }
      for (int k = 1; k <= 3; ++k) {
        double x = 0.0;
        if (!parse_double(tok[k], x)) {
          throw InvalidInputError(pointer, at_line(line_no) + "bad number '" + std::string(tok[k]) + "'");
        }
        coords.push_back(x);
      }
      // Further values (w, or vertex colours some writers add) are not ours to interpret.
    } else if (tok[0] == "f") {
      const std::size_t n = tok.size() - 1;
      if (n != 3 && n != 4) {
        throw InvalidInputError(pointer, at_line(line_no) + "face with " + std::to_string(n) +
                                             " vertices; only triangles and quads are supported");
      }
      PendingFace face;
      face.size = static_cast<int>(n);
      face.line = line_no;
      const long long defined = static_cast<long long>(coords.size() / 3);
      for (std::size_t k = 0; k < n; ++k) {
        const std::string_view corner = tok[k + 1];
        // a | a/b | a//c | a/b/c: split at '/', at most three parts, the first one required.
        std::array<std::string_view, 3> part{};
        int parts = 0;
        std::size_t start = 0;
        bool too_many = false;
        while (true) {
          const std::size_t slash = corner.find('/', start);
          const std::string_view p = corner.substr(start, slash == std::string_view::npos ? slash : slash - start);
          if (parts == 3) {
            too_many = true;
            break;
          }
          part[parts++] = p;
          if (slash == std::string_view::npos) break;
          start = slash + 1;
        }
        long long idx = 0;
        bool ok = !too_many && parse_int(part[0], idx);
        for (int p = 1; ok && p < parts; ++p) {
          long long ignored = 0;
          ok = part[p].empty() || parse_int(part[p], ignored);
        }
        if (!ok) {
          throw InvalidInputError(pointer, at_line(line_no) + "bad face corner '" + std::string(corner) +
                                               "'; expected a, a/b, a//c or a/b/c with integer indices");
        }
        if (idx == 0) {
          throw InvalidInputError(pointer, at_line(line_no) + "vertex index 0 is invalid; OBJ indices start at 1");
        }
        if (idx < 0) {
          // Relative: -1 is the last vertex defined before this line. (Compared as
          // idx < -defined: -idx overflows for the most negative long long.)
          if (idx < -defined) {
            throw InvalidInputError(pointer, at_line(line_no) + "relative vertex index " + std::to_string(idx) +
                                                 " is out of range; " + std::to_string(defined) +
                                                 " vertices are defined before this line");
          }
          idx = defined + idx + 1;
        }
        face.index[k] = idx;  // 1-based, positive
      }
      pending.push_back(face);
    }
    // Every other statement (vt, vn, vp, o, g, s, l, usemtl, mtllib, ...) is not geometry we use.
  }

  ControlMesh mesh;
  const long long nv = static_cast<long long>(coords.size() / 3);
  mesh.positions.resize(nv, 3);
  for (long long i = 0; i < nv; ++i) {
    for (int c = 0; c < 3; ++c) mesh.positions(i, c) = coords[3 * i + c];
  }
  mesh.faces.reserve(pending.size());
  for (const PendingFace& pf : pending) {
    Face f;
    for (int k = 0; k < pf.size; ++k) {
      if (pf.index[k] > nv) {
        throw InvalidInputError(pointer, at_line(pf.line) + "vertex index " + std::to_string(pf.index[k]) +
                                             " is out of range; the file has " + std::to_string(nv) + " vertices");
      }
      f.v[k] = static_cast<int>(pf.index[k] - 1);
    }
    mesh.faces.push_back(f);
  }
  return mesh;
}

ControlMesh read_obj_file(const std::string& path) { return read_obj(read_file(path)); }

std::string write_obj(const Tessellation& tess) {
  const int nv = tess.num_vertices();
  const bool with_normals = tess.normals.rows() == nv && nv > 0;
  int tris = 0;
  for (const Face& f : tess.faces) tris += f.is_quad() ? 0 : 1;
  const int quads = static_cast<int>(tess.faces.size()) - tris;

  std::string out;
  out.reserve(static_cast<std::size_t>(nv) * (with_normals ? 140 : 70) + tess.faces.size() * 48 + 128);
  out += "# Subflow surface: " + std::to_string(nv) + " vertices, " + std::to_string(tris) + " triangles, " +
         std::to_string(quads) + " quads\n";
  for (int i = 0; i < nv; ++i) {
    out += 'v';
    for (int c = 0; c < 3; ++c) {
      out += ' ';
      append_double(out, tess.positions(i, c));
    }
    out += '\n';
  }
  if (with_normals) {
    for (int i = 0; i < nv; ++i) {
      out += "vn";
      for (int c = 0; c < 3; ++c) {
        out += ' ';
        append_double(out, tess.normals(i, c));
      }
      out += '\n';
    }
  }
  for (const Face& f : tess.faces) {
    out += 'f';
    for (int k = 0; k < f.size(); ++k) {
      out += ' ';
      append_int(out, f.v[k] + 1);
      if (with_normals) {
        out += "//";
        append_int(out, f.v[k] + 1);
      }
    }
    out += '\n';
  }
  return out;
}

}  // namespace subflow
