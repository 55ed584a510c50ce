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

// Formula children: inline up to three, on the heap beyond; copies keep them and a
// moved-from list is empty (a dangling heap pointer with the old size would not be).
TEST(Problem, FormulaChildLists) {
  ss::Problem p;
  const int b = p.add_ball({0, 0, 0}, 1), h = p.add_halfspace({0, 0, 1}, 0.5);
  std::vector<int> leaves;
  for (int i = 0; i < 5; ++i) leaves.push_back(i % 2 ? p.inside(b) : p.outside(h));
  const int small = p.all_of({leaves[0], leaves[1]});
  const int large = p.any_of(leaves);
  const auto& kids_small = p.nodes()[static_cast<std::size_t>(small)].children;
  const auto& kids_large = p.nodes()[static_cast<std::size_t>(large)].children;
  EXPECT_EQ(std::vector<int>(kids_small.begin(), kids_small.end()), (std::vector<int>{leaves[0], leaves[1]}));
  EXPECT_EQ(std::vector<int>(kids_large.begin(), kids_large.end()), leaves);
  for (const std::vector<int>& v : {std::vector<int>{4, 5}, std::vector<int>{1, 2, 3, 4, 5}}) {
    ss::NodeList a(v);
    ss::NodeList copy = a;
    EXPECT_EQ(std::vector<int>(copy.begin(), copy.end()), v);
    const ss::NodeList moved = std::move(a);
    EXPECT_EQ(std::vector<int>(moved.begin(), moved.end()), v);
    EXPECT_TRUE(a.empty());  // NOLINT(bugprone-use-after-move): the contract under test
    EXPECT_EQ(a.begin(), a.end());
    ss::NodeList assigned{9};
    assigned = std::move(copy);
    EXPECT_EQ(std::vector<int>(assigned.begin(), assigned.end()), v);
  }
}
