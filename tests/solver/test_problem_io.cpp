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

namespace {
std::string nested(int depth, const std::string& leaf) {
  std::string e;
  for (int i = 0; i < depth; ++i) e += "not(";
  e += leaf;
  return e + std::string(static_cast<std::size_t>(depth), ')');
}
std::string nested_not(int depth) { return "site 0 0 0\nball b 0 0 0 1\nregion " + nested(depth, "inside(b)") + "\n"; }
}  // namespace

// The region expression is parsed and evaluated recursively: 100,000 nested not(...)
// overflowed the stack (fuzzing, 2026-12-23). Up to the limit it parses; beyond it the
// error names the line, for the parser's recursion and for the Problem's own check
// (a forbidden region's node is 3 deep, so its nesting reaches the limit first).
TEST(ProblemIo, DeepNestingIsAnError) {
  const int limit = ss::Problem::kMaxFormulaDepth;
  const ss::Problem ok = ss::parse_problem(nested_not(limit - 1));  // the leaf is one more level
  EXPECT_EQ(ok.nodes().size(), static_cast<std::size_t>(limit));
  EXPECT_NE(error_of(nested_not(limit)).find("p.txt:3: the region expression is nested deeper than 1000 levels"),
            std::string::npos);
  EXPECT_NE(error_of(nested_not(100000)).find("p.txt:3: the region expression is nested deeper"), std::string::npos);
  const std::string forbidden =
      "site 0 0 0\nforbidden f 0 0 0.1 1  0 0 -0.1 1  0 0 1 0 0.05\nregion " + nested(limit - 2, "f") + "\n";
  EXPECT_NE(error_of(forbidden).find("p.txt:3: formula: nested deeper than 1000 levels"), std::string::npos);
}

// Formula nodes name existing primitives and earlier nodes only, and nest at most
// kMaxFormulaDepth deep; the region's root is a node or -1.
TEST(Problem, FormulaNodesAreChecked) {
  ss::Problem p;
  const int b = p.add_ball({0, 0, 0}, 1);
  EXPECT_THROW(p.inside(b + 1), std::invalid_argument);
  EXPECT_THROW(p.outside(-1), std::invalid_argument);
  int node = p.inside(b);
  EXPECT_THROW(p.negation(node + 1), std::invalid_argument);  // itself: a cycle
  EXPECT_THROW(p.all_of({node, 7}), std::invalid_argument);
  EXPECT_THROW(p.any_of(std::vector<int>{-2}), std::invalid_argument);
  for (int depth = 2; depth <= ss::Problem::kMaxFormulaDepth; ++depth) node = p.negation(node);
  EXPECT_THROW(p.negation(node), std::invalid_argument);
  EXPECT_THROW(p.all_of({p.inside(b), node}), std::invalid_argument);
  EXPECT_THROW(p.set_feasible_region(static_cast<int>(p.nodes().size())), std::invalid_argument);
  EXPECT_THROW(p.set_feasible_region(-2), std::invalid_argument);
  p.set_feasible_region(node);  // 999 nots of inside(b): outside b
  EXPECT_FALSE(p.contains_point({0.5, 0, 0}));
  EXPECT_TRUE(p.contains_point({5, 0, 0}));
  p.set_feasible_region(-1);
  EXPECT_TRUE(p.contains_point({0.5, 0, 0}));
}
