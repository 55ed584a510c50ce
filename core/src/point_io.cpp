#include <algorithm>
#include <snowglobe/core/point_io.hpp>

#include <charconv>
#include <cstdio>
#include <fstream>
#include <string_view>

#include <snowglobe/predicates/range.hpp>

namespace snowglobe::core {

namespace {

std::string describe(const std::string& file, std::size_t line, const std::string& what) {
  return file + ":" + std::to_string(line) + ": " + what;
}

// Whitespace-separated tokens of one line, comments removed.
std::vector<std::string_view> tokens(std::string_view s) {
  if (const auto hash = s.find('#'); hash != std::string_view::npos) s = s.substr(0, hash);
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r' || s[i] == ',')) ++i;
    std::size_t j = i;
    while (j < s.size() && s[j] != ' ' && s[j] != '\t' && s[j] != '\r' && s[j] != ',') ++j;
    if (j > i) out.push_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

double parse_double(std::string_view tok, const std::string& file, std::size_t line) {
  double x = 0;
  const auto [ptr, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), x);
  if (ec != std::errc() || ptr != tok.data() + tok.size())
    throw ParseError(file, line, "'" + std::string(tok) + "' is not a number");
  return x;
}

long parse_long(std::string_view tok, const std::string& file, std::size_t line) {
  long x = 0;
  const auto [ptr, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), x);
  if (ec != std::errc() || ptr != tok.data() + tok.size())
    throw ParseError(file, line, "'" + std::string(tok) + "' is not an integer");
  return x;
}

// Shortest round-trip form: std::to_string's %f prints 1e-50 as 0.000000 and 1e300 as
// 301 digits, neither of which tells the user which value was out of range.
std::string shortest(double x) {
  char buf[32];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, x).ptr);
}

void add_point(PointSet& ps, const double p[3], const std::string& file, std::size_t line) {
  for (int k = 0; k < 3; ++k)
    if (!predicates::is_admissible(p[k]))
      throw ParseError(file, line, "coordinate " + std::string(1, "xyz"[k]) + " = " + shortest(p[k]) +
                                       " is outside the exact range (finite, 0 or magnitude in [2^" +
                                       std::to_string(predicates::kMinExponent) + ", 2^" +
                                       std::to_string(predicates::kMaxExponent) + "])");
  ps.xyz.insert(ps.xyz.end(), p, p + 3);
  ps.line.push_back(line);
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

ParseError::ParseError(const std::string& file, std::size_t line, const std::string& what)
    : std::runtime_error(describe(file, line, what)), file_(file), line_(line) {}

PointSet read_points(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError("cannot open '" + path + "' for reading");
  PointSet ps;
  std::string text;
  std::size_t lineno = 0;
  if (ends_with(path, ".node")) {
    long count = -1, attributes = 0, markers = 0, expected_index = -1;
    while (std::getline(in, text)) {
      ++lineno;
      const auto tok = tokens(text);
      if (tok.empty()) continue;
      if (count < 0) {
        if (tok.size() < 2) throw ParseError(path, lineno, "header needs '<#points> <dimension> [<#attributes> <#markers>]'");
        count = parse_long(tok[0], path, lineno);
        const long dim = parse_long(tok[1], path, lineno);
        if (tok.size() > 2) attributes = parse_long(tok[2], path, lineno);
        if (tok.size() > 3) markers = parse_long(tok[3], path, lineno);
        if (count < 0) throw ParseError(path, lineno, "negative point count");
        if (dim != 3) throw ParseError(path, lineno, "dimension is " + std::to_string(dim) + ", expected 3");
        if (attributes < 0 || markers < 0 || markers > 1)
          throw ParseError(path, lineno, "bad attribute or marker count");
        if (count == 0) break;
        continue;
      }
      const std::size_t want = 4 + static_cast<std::size_t>(attributes + markers);
      if (tok.size() != want)
        throw ParseError(path, lineno, "expected " + std::to_string(want) + " fields, found " + std::to_string(tok.size()));
      const long index = parse_long(tok[0], path, lineno);
      if (expected_index < 0) {
        if (index != 0 && index != 1) throw ParseError(path, lineno, "first point index must be 0 or 1");
        expected_index = index;
      }
      if (index != expected_index)
        throw ParseError(path, lineno, "point index " + std::to_string(index) + ", expected " + std::to_string(expected_index));
      ++expected_index;
      const double p[3] = {parse_double(tok[1], path, lineno), parse_double(tok[2], path, lineno),
                           parse_double(tok[3], path, lineno)};
      add_point(ps, p, path, lineno);
      if (static_cast<long>(ps.size()) == count) break;
    }
    if (count < 0) throw ParseError(path, lineno, "missing header");
    if (static_cast<long>(ps.size()) != count)
      throw ParseError(path, lineno, "file ends after " + std::to_string(ps.size()) + " of " + std::to_string(count) + " points");
    return ps;
  }
  if (ends_with(path, ".off")) {
    // OFF: "OFF", then "<#vertices> <#faces> [<#edges>]", the vertices, then the faces
    // "<n> i_1 .. i_n [colour]". The faces do not shape the domain here (it is the
    // vertices' convex hull) but they are checked: a face naming a vertex the file does
    // not have means the file is not what the user thinks it is.
    long count = -1, faces = -1, faces_read = 0;
    bool magic = false;
    while (std::getline(in, text)) {
      ++lineno;
      auto tok = tokens(text);
      if (tok.empty()) continue;
      if (!magic) {
        if (tok[0] != "OFF") throw ParseError(path, lineno, "expected the 'OFF' header");
        magic = true;
        tok.erase(tok.begin());
        if (tok.empty()) continue;
      }
      if (count < 0) {
        if (tok.size() < 2) throw ParseError(path, lineno, "expected '<#vertices> <#faces> [<#edges>]'");
        count = parse_long(tok[0], path, lineno);
        faces = parse_long(tok[1], path, lineno);
        if (count < 0) throw ParseError(path, lineno, "negative vertex count");
        if (faces < 0) throw ParseError(path, lineno, "negative face count");
        if (count == 0 && faces == 0) break;
        continue;
      }
      if (static_cast<long>(ps.size()) < count) {
        if (tok.size() != 3)
          throw ParseError(path, lineno, "expected a vertex 'x y z', found " + std::to_string(tok.size()) + " fields");
        const double p[3] = {parse_double(tok[0], path, lineno), parse_double(tok[1], path, lineno),
                             parse_double(tok[2], path, lineno)};
        add_point(ps, p, path, lineno);
        if (static_cast<long>(ps.size()) == count && faces == 0) break;
        continue;
      }
      const long n = parse_long(tok[0], path, lineno);
      const auto face = [&] { return "face " + std::to_string(faces_read); };
      if (n < 3) throw ParseError(path, lineno, face() + " has " + std::to_string(n) + " vertices, expected at least 3");
      if (static_cast<long>(tok.size()) < n + 1)
        throw ParseError(path, lineno, face() + " lists " + std::to_string(tok.size() - 1) + " of its " + std::to_string(n) + " vertices");
      for (long k = 1; k <= n; ++k) {
        const long v = parse_long(tok[static_cast<std::size_t>(k)], path, lineno);
        if (v < 0 || v >= count)
          throw ParseError(path, lineno, face() + " names vertex " + std::to_string(v) +
                                             (count == 0 ? ", but the file has no vertices"
                                                         : ", but the vertices are 0.." + std::to_string(count - 1)));
      }
      if (++faces_read == faces) break;
    }
    if (count < 0) throw ParseError(path, lineno, "missing OFF header");
    if (static_cast<long>(ps.size()) != count)
      throw ParseError(path, lineno, "file ends after " + std::to_string(ps.size()) + " of " + std::to_string(count) + " vertices");
    if (faces_read != faces)
      throw ParseError(path, lineno, "file ends after " + std::to_string(faces_read) + " of " + std::to_string(faces) + " faces");
    return ps;
  }
  while (std::getline(in, text)) {
    ++lineno;
    const auto tok = tokens(text);
    if (tok.empty()) continue;
    if (tok.size() != 3) throw ParseError(path, lineno, "expected 'x y z', found " + std::to_string(tok.size()) + " fields");
    const double p[3] = {parse_double(tok[0], path, lineno), parse_double(tok[1], path, lineno),
                         parse_double(tok[2], path, lineno)};
    add_point(ps, p, path, lineno);
  }
  return ps;
}

void write_file_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError("cannot open '" + tmp + "' for writing");
    out << text;
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      throw IoError("cannot write '" + tmp + "'");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw IoError("cannot rename '" + tmp + "' to '" + path + "'");
  }
}

std::vector<FaceRecord> hull_faces(const Delaunay& dt) {
  std::vector<FaceRecord> out;
  out.reserve(dt.num_ghost_tets());
  // A ghost tet (a, b, c, ghost) is oriented as if the ghost were beyond the hull facet,
  // so (a, b, c) turns counterclockwise seen from outside (tet_mesh.hpp).
  for (TetId t = 0; t < dt.tet_capacity(); ++t) {
    if (dt.is_dead(t) || !dt.is_ghost(t)) continue;
    const VertexId* v = dt.vertices(t);
    out.push_back({{v[0], v[1], v[2]}, 1});
  }
  return out;
}

void write_tetgen(const Delaunay& dt, const std::string& prefix) {
  const std::vector<FaceRecord> faces = dt.dimension() == 3 ? hull_faces(dt) : std::vector<FaceRecord>{};
  write_tetgen(dt, prefix, {}, faces);
}

namespace {
// Numbers appended as ostream would write them (integers; doubles with precision 17,
// %.17g) but through to_chars: formatting through a stream was most of writing a mesh.
void append_integer(std::string& out, std::uint64_t x) {
  char buf[24];
  out.append(buf, std::to_chars(buf, buf + sizeof buf, x).ptr);
}
void append_double(std::string& out, double x) {
  char buf[32];
  out.append(buf, std::to_chars(buf, buf + sizeof buf, x, std::chars_format::general, 17).ptr);
}
}  // namespace

void write_tetgen(const Delaunay& dt, const std::string& prefix, std::span<const TetId> skip,
                  std::span<const FaceRecord> faces) {
  std::vector<std::uint32_t> number(dt.vertex_capacity(), 0);
  std::string node, ele;
  std::uint32_t n = 0;
  for (VertexId v = 0; v < dt.vertex_capacity(); ++v)
    if (dt.in_mesh(v)) number[v] = ++n;
  node.reserve(80 * (std::size_t{n} + 1));
  // TetGen's point boundary markers: 1 on the boundary (a vertex of a face), 0 inside.
  std::vector<std::uint8_t> on_boundary(dt.vertex_capacity(), 0);
  for (const FaceRecord& f : faces)
    for (VertexId v : f.v) on_boundary[v] = 1;
  append_integer(node, n);
  node += "  3  0  1\n";
  for (VertexId v = 0; v < dt.vertex_capacity(); ++v) {
    if (!dt.in_mesh(v)) continue;
    const double* p = dt.point(v);
    append_integer(node, number[v]);
    for (int k = 0; k < 3; ++k) {
      node += "  ";
      append_double(node, p[k]);
    }
    node += on_boundary[v] ? "  1\n" : "  0\n";
  }
  std::vector<TetId> sorted(skip.begin(), skip.end());
  std::sort(sorted.begin(), sorted.end());
  ele.reserve(40 * (dt.num_finite_tets() + 1));
  append_integer(ele, dt.num_finite_tets() - sorted.size());
  ele += "  4  0\n";
  std::uint64_t k = 0;
  dt.for_each_finite_tet([&](TetId t) {
    if (std::binary_search(sorted.begin(), sorted.end(), t)) return;
    const VertexId* v = dt.vertices(t);
    append_integer(ele, ++k);
    for (int i = 0; i < 4; ++i) {
      ele += "  ";
      append_integer(ele, number[v[i]]);
    }
    ele += '\n';
  });
  // TetGen's .face: "<#faces> <1: markers>", then "<index> a b c <marker>".
  std::string face;
  face.reserve(40 * (faces.size() + 1));
  append_integer(face, faces.size());
  face += "  1\n";
  k = 0;
  for (const FaceRecord& f : faces) {
    append_integer(face, ++k);
    for (VertexId v : f.v) {
      face += "  ";
      append_integer(face, number[v]);
    }
    face += "  " + std::to_string(f.marker) + '\n';
  }
  write_file_atomically(prefix + ".node", node);
  write_file_atomically(prefix + ".ele", ele);
  write_file_atomically(prefix + ".face", face);
}

}  // namespace snowglobe::core
