#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

#include <snowglobe/core/delaunay.hpp>
#include <snowglobe/core/point_io.hpp>

namespace sc = snowglobe::core;
namespace fs = std::filesystem;

namespace {
std::string temp_file(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("snowglobe_test_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(p) << text;
  return p.string();
}
std::string slurp(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
// The points and their centroid (inside their hull when it is 3D).
std::vector<double> with_centroid(std::vector<double> xyz) {
  double c[3] = {0, 0, 0};
  const double n = static_cast<double>(xyz.size() / 3);
  for (std::size_t i = 0; i < xyz.size(); ++i) c[i % 3] += xyz[i] / n;
  xyz.insert(xyz.end(), c, c + 3);
  return xyz;
}
std::string parse_error(const std::string& path) {
  try {
    sc::read_points(path);
  } catch (const sc::ParseError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(PointIo, ReadsXyzAndNode) {
  const auto xyz = sc::read_points(temp_file("a.xyz", "# comment\n0 0 0\n\n1 0 0  # trailing\n0 1 0\n0 0 1\n"));
  EXPECT_EQ(xyz.size(), 4u);
  EXPECT_EQ(xyz.line[3], 6u);
  const auto node = sc::read_points(temp_file("a.node", "# tetgen\n3 3 1 1\n1 0 0 0 5.0 1\n2 1 0 0 5.0 0\n3 0 1 2 5.0 1\n"));
  ASSERT_EQ(node.size(), 3u);
  EXPECT_EQ(node.xyz[8], 2.0);
  const auto zero = sc::read_points(temp_file("b.node", "2 3 0 0\n0 1 2 3\n1 4 5 6\n"));
  EXPECT_EQ(zero.xyz[3], 4.0);
}

TEST(PointIo, ReadsOffVertices) {
  const auto off = sc::read_points(temp_file("a.off", "OFF\n4 4 0\n\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n"
                                                         "3 0 2 3 255 0 0\n3 1 2 3\n"));
  EXPECT_EQ(off.size(), 4u);
  EXPECT_EQ(off.xyz[11], 1.0);
  EXPECT_NE(parse_error(temp_file("b.off", "OFX\n")).find(":1: expected the 'OFF' header"), std::string::npos);
  EXPECT_NE(parse_error(temp_file("c.off", "OFF\n3 1 0\n0 0 0\n1 1\n")).find(":4: expected a vertex"), std::string::npos);
  // The faces do not shape the domain, but a face naming a missing vertex, a short face
  // line or a missing face means the file is not what it claims to be.
  const std::string head = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n";
  EXPECT_NE(parse_error(temp_file("d.off", head + "3 0 1 3\n")).find(":6: face 0 names vertex 3, but the vertices are 0..2"),
            std::string::npos)
      << parse_error(temp_file("d.off", head + "3 0 1 3\n"));
  EXPECT_NE(parse_error(temp_file("e.off", head + "3 0 1\n")).find(":6: face 0 lists 2 of its 3 vertices"), std::string::npos);
  EXPECT_NE(parse_error(temp_file("f.off", head + "2 0 1\n")).find(":6: face 0 has 2 vertices"), std::string::npos);
  EXPECT_NE(parse_error(temp_file("g.off", head)).find("file ends after 0 of 1 faces"), std::string::npos);
  EXPECT_NE(parse_error(temp_file("h.off", "OFF\n3 -1 0\n")).find(":2: negative face count"), std::string::npos);
  EXPECT_EQ(sc::read_points(temp_file("i.off", head + "3 0 1 2\n")).size(), 3u);
}

TEST(PointIo, ParseErrorsNameFileAndLine) {
  const std::string bad_number = temp_file("c.xyz", "0 0 0\n1 x 0\n");
  EXPECT_NE(parse_error(bad_number).find(bad_number + ":2: 'x' is not a number"), std::string::npos)
      << parse_error(bad_number);
  EXPECT_NE(parse_error(temp_file("d.xyz", "0 0 0\n1 2\n")).find(":2: expected 'x y z', found 2"), std::string::npos);
  EXPECT_NE(parse_error(temp_file("e.xyz", "0 0 nan\n")).find(":1: coordinate z"), std::string::npos);
  EXPECT_NE(parse_error(temp_file("f.xyz", "1e300 0 0\n")).find("x = 1e+300 is outside the exact range"), std::string::npos)
      << parse_error(temp_file("f.xyz", "1e300 0 0\n"));
  // A tiny value is named as it is, not rounded to 0.000000.
  EXPECT_NE(parse_error(temp_file("f2.xyz", "0 1e-50 0\n")).find("y = 1e-50 is outside"), std::string::npos);
  EXPECT_NE(parse_error(temp_file("g.node", "3 3 0 0\n1 0 0 0\n3 1 1 1\n")).find(":3: point index 3, expected 2"),
            std::string::npos);
  EXPECT_NE(parse_error(temp_file("h.node", "3 2 0 0\n")).find(":1: dimension is 2"), std::string::npos);
  EXPECT_NE(parse_error(temp_file("i.node", "3 3 0 0\n1 0 0 0\n")).find("file ends after 1 of 3 points"),
            std::string::npos);
  EXPECT_THROW(sc::read_points("/nonexistent/dir/x.xyz"), sc::IoError);
}

TEST(PointIo, WritesTetgenFilesOneBased) {
  sc::Delaunay dt;
  dt.insert_range(std::vector<double>{0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0});
  const std::string prefix = (fs::temp_directory_path() / ("snowglobe_out_" + std::to_string(::getpid()))).string();
  sc::write_tetgen(dt, prefix);
  EXPECT_EQ(slurp(prefix + ".node").substr(0, 12), "4  3  0  1\n1");
  const std::string ele = slurp(prefix + ".ele");
  EXPECT_EQ(ele.substr(0, 9), "1  4  0\n1");
  // The hull's four triangles, marker 1, each counterclockwise seen from outside: its
  // right-hand normal points away from the tet's centroid (the .node numbering is the
  // input order, the duplicate left out).
  std::istringstream face(slurp(prefix + ".face"));
  int count = 0, markers = 0;
  face >> count >> markers;
  ASSERT_EQ(count, 4);
  EXPECT_EQ(markers, 1);
  const double pts[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  int seen = 0;
  for (int i = 0; i < count; ++i) {
    int index = 0, a = 0, b = 0, c = 0, marker = 0;
    face >> index >> a >> b >> c >> marker;
    ASSERT_TRUE(face && index == i + 1 && marker == 1 && a >= 1 && a <= 4 && b >= 1 && b <= 4 && c >= 1 && c <= 4);
    const double *pa = pts[a - 1], *pb = pts[b - 1], *pc = pts[c - 1];
    double u[3], w[3], n[3], g[3];
    for (int k = 0; k < 3; ++k) u[k] = pb[k] - pa[k], w[k] = pc[k] - pa[k], g[k] = (pa[k] + pb[k] + pc[k]) / 3 - 0.25;
    n[0] = u[1] * w[2] - u[2] * w[1], n[1] = u[2] * w[0] - u[0] * w[2], n[2] = u[0] * w[1] - u[1] * w[0];
    EXPECT_GT(n[0] * g[0] + n[1] * g[1] + n[2] * g[2], 0) << "face " << i + 1 << " turns inwards";
    seen |= 1 << (9 - a - b - c);  // bit v - 1 for the vertex v the face leaves out
  }
  EXPECT_EQ(seen, 15);
  EXPECT_FALSE(fs::exists(prefix + ".node.tmp"));
  EXPECT_FALSE(fs::exists(prefix + ".face.tmp"));
  EXPECT_THROW(sc::write_tetgen(dt, "/nonexistent/dir/out"), sc::IoError);
}

// The .node coordinates are written as a stream with precision 17 would write them (the
// oracle here), and read back bit for bit: magnitudes from 1e-9 to 1e20, negative zero,
// and thirds that need all 17 digits.
TEST(PointIo, TetgenCoordinatesRoundTripInStreamFormat) {
  std::vector<double> xyz = {0.1,   -2.5e-7, 1e20, 1.0 / 3, 7,      -3.25, 123456.789, -1e-9,
                                   2,     -0.0,    0.5,  1e-5,    2.0 / 3, 4e3,  -5,         1e15,
                                   0.25,  3e-3};
  xyz = with_centroid(xyz);  // an interior point, for the boundary markers
  sc::Delaunay dt;
  dt.insert_range(xyz);
  ASSERT_EQ(dt.dimension(), 3);
  const std::string prefix = (fs::temp_directory_path() / ("snowglobe_fmt_" + std::to_string(::getpid()))).string();
  sc::write_tetgen(dt, prefix);
  std::ostringstream expect;
  expect.precision(17);
  expect << dt.num_vertices() << "  3  0  1\n";
  // The boundary marker: 1 on the hull (a vertex of a ghost tet), 0 inside.
  std::vector<int> on_hull(dt.vertex_capacity(), 0);
  for (sc::TetId t = 0; t < dt.tet_capacity(); ++t)
    if (!dt.is_dead(t) && dt.is_ghost(t))
      for (int i = 0; i < 3; ++i) on_hull[dt.vertices(t)[i]] = 1;
  std::uint32_t n = 0, inside = 0;
  for (sc::VertexId v = 0; v < dt.vertex_capacity(); ++v) {
    if (!dt.in_mesh(v)) continue;
    const double* p = dt.point(v);
    expect << ++n << "  " << p[0] << "  " << p[1] << "  " << p[2] << "  " << on_hull[v] << "\n";
    inside += on_hull[v] == 0;
  }
  EXPECT_GT(inside, 0u) << "the test needs an interior point";
  EXPECT_EQ(slurp(prefix + ".node"), expect.str());
  const auto back = sc::read_points(prefix + ".node");
  ASSERT_EQ(back.xyz.size(), xyz.size());
  for (std::size_t i = 0; i < xyz.size(); ++i) {
    EXPECT_EQ(back.xyz[i], xyz[i]) << "coordinate " << i;
    EXPECT_EQ(std::signbit(back.xyz[i]), std::signbit(xyz[i])) << "coordinate " << i;
  }
}
