#include <gtest/gtest.h>

#include <snowglobe/solver/kkt_enumerator.hpp>
#include <snowglobe/solver/problem_io.hpp>

namespace ss = snowglobe::solver;

namespace {
std::string error_of(const std::string& text) {
  try {
    ss::parse_problem(text, "p.txt");
  } catch (const ss::ProblemParseError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(ProblemIo, ParsesAndSolves) {
  const ss::Problem p = ss::parse_problem(
      "# antipode\nsite 0.3 0 0\nball globe 0 0 0 1\nhalfspace h 0 0 1 5\nregion and(inside(globe), inside(h))\n");
  ASSERT_EQ(p.sites().size(), 1u);
  ASSERT_EQ(p.primitives().size(), 2u);
  const ss::SolverResult r = ss::solve_pruned(p);
  ASSERT_EQ(r.status, ss::SolverResult::Status::Optimal);
  EXPECT_DOUBLE_EQ(r.point[0], -1.0);
}

TEST(ProblemIo, ForbiddenRegionsAndNesting) {
  const ss::Problem p = ss::parse_problem(
      "site 0 0 0\nsite 1 0 0\nball g 0.5 0 0 1\n"
      "forbidden f 0.5 0 0.1 0.6  0.5 0 -0.1 0.6  0 0 1 0 0.05\n"
      "region and(inside(g), or(not(f), outside(g)))\n");
  EXPECT_EQ(p.primitives().size(), 5u);
  EXPECT_EQ(ss::solve_brute_force(p).status, ss::SolverResult::Status::Optimal);
}

TEST(ProblemIo, WeightedPlanes) {
  const ss::Problem p = ss::parse_problem("plane 0 0 1 0 1\nball g 0 0 0 1\nregion inside(g)\n");
  ASSERT_EQ(p.weighted_planes().size(), 1u);
  const ss::SolverResult r = ss::solve_pruned(p);
  ASSERT_EQ(r.status, ss::SolverResult::Status::Optimal);
  EXPECT_NEAR(r.value_lo, 1.0, 1e-15);
}

TEST(ProblemIo, ErrorsNameTheLine) {
  EXPECT_NE(error_of("site 0 0\n").find("p.txt:1: expected 'site X Y Z', found 2"), std::string::npos);
  EXPECT_NE(error_of("site 0 0 0\nball b 0 0 0 -1\n").find("p.txt:2: ball radius must be positive"), std::string::npos);
  EXPECT_NE(error_of("site 0 0 0\nball b 0 0 x 1\n").find("p.txt:2: 'x' is not a finite number"), std::string::npos);
  EXPECT_NE(error_of("site 0 0 0\nball b 0 0 0 1\nregion and(inside(b), inside(c))\n").find("p.txt:3: 'c' is not a ball"),
            std::string::npos);
  EXPECT_NE(error_of("site 0 0 0\nball b 0 0 0 1\nregion xor(inside(b))\n").find("unknown operator 'xor'"), std::string::npos);
  EXPECT_NE(error_of("site 0 0 0\nball b 0 0 0 1\nregion inside(b) junk\n").find("unexpected 'junk'"), std::string::npos);
  EXPECT_NE(error_of("site 0 0 0\nball b 0 0 0 1\nball b 1 1 1 1\n").find("p.txt:3: name 'b' is already defined"),
            std::string::npos);
  EXPECT_NE(error_of("site 0 0 0\nsimplex 0 4\n").find("p.txt:2: simplex index '4'"), std::string::npos);
  EXPECT_NE(error_of("site 0 0 0\n").find("no region given"), std::string::npos);
  EXPECT_NE(error_of("site 0 0 0\nplane 0 0 1 0 1\n").find("p.txt:2: a problem has sites or weighted planes"),
            std::string::npos);
  EXPECT_NE(error_of("plane 0 0 1 0 -1\n").find("p.txt:1: plane weight must be positive"), std::string::npos);
  EXPECT_NE(error_of("sight 0 0 0\n").find("p.txt:1: unknown statement 'sight'"), std::string::npos);
  EXPECT_THROW(ss::read_problem("/nonexistent/problem.txt"), ss::ProblemParseError);
}
