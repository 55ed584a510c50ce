#pragma once
// Point-set input and TetGen output.
//
// Input: plain text .xyz (one "x y z" per line; blank lines and '#' comments ignored;
// extra columns are an error) and TetGen .node ("<#points> <dim=3> <#attributes>
// <#markers 0|1>", then "<index> x y z [attributes] [marker]", indices consecutive from
// 0 or 1), and the vertices of an OFF file (its faces are checked -- arity, indices in
// range, as many as the header says -- but do not shape the domain, which is the
// vertices' convex hull). Output: TetGen .node/.ele as the TetGen manual documents them,
// 1-based, tets positively oriented (right-handed, as TetGen writes them), and .face
// (boundary triangles with markers). Files are written to a temporary name and renamed,
// so a failed write never leaves a partial file.

#include <array>
#include <cstddef>
#include <stdexcept>
#include <span>
#include <string>
#include <vector>

#include <snowglobe/core/delaunay.hpp>

namespace snowglobe::core {

// A syntax or content error in an input file; the message names file and line.
class ParseError : public std::runtime_error {
 public:
  ParseError(const std::string& file, std::size_t line, const std::string& what);
  const std::string& file() const noexcept { return file_; }
  std::size_t line() const noexcept { return line_; }

 private:
  std::string file_;
  std::size_t line_;
};

// An I/O failure (cannot open, cannot write); the message names the file.
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct PointSet {
  std::vector<double> xyz;    // 3 per point
  std::vector<std::size_t> line;  // source line of each point, for error messages
  std::size_t size() const noexcept { return xyz.size() / 3; }
};

// Reads .xyz, .node or .off (by extension; anything else is read as .xyz). Every coordinate
// is checked admissible for the exact predicates (else ParseError naming the line).
PointSet read_points(const std::string& path);

// A boundary triangle for PREFIX.face: its vertices, counterclockwise seen from outside
// the mesh (the right-hand normal points out), and its boundary marker.
struct FaceRecord {
  std::array<VertexId, 3> v;
  int marker;
};

// The convex hull's triangles (one per ghost tet), counterclockwise seen from outside,
// marker 1 (TetGen's marker for a hull face of a point set). O(number of tets).
std::vector<FaceRecord> hull_faces(const Delaunay& dt);

// Writes PREFIX.node and PREFIX.ele of the finite tets, and PREFIX.face of the hull
// (hull_faces); vertices not in the triangulation (duplicates, removed) are left out and
// the rest renumbered from 1, in .ele and .face alike. Each .node point carries TetGen's
// boundary marker: 1 for a vertex of a .face triangle, 0 for the others.
void write_tetgen(const Delaunay& dt, const std::string& prefix);
// The same without the finite tets in skip (distinct ids; e.g. refine's flat boundary
// tets) and with faces (vertices in the triangulation) as PREFIX.face.
void write_tetgen(const Delaunay& dt, const std::string& prefix, std::span<const TetId> skip,
                  std::span<const FaceRecord> faces);

// Writes text to path through a temporary file and an atomic rename.
void write_file_atomically(const std::string& path, const std::string& text);

}  // namespace snowglobe::core
