#pragma once
// A small text format for solver problems, so instances can be shared and reproduced
// (snowglobe solve FILE). One statement per line, '#' starts a comment:
//
//   site X Y Z                        a distance function |x - (X, Y, Z)|
//   plane NX NY NZ D W                or a weighted plane distance W |n.x - D| (not both kinds)
//   ball NAME CX CY CZ R              a primitive: inside means |x - c| <= R
//   halfspace NAME NX NY NZ D         a primitive: inside means n.x <= D
//   torus NAME AX AY AZ BX BY BZ R    a primitive: the solid spindle torus of the segment AB
//                                     with generating radius R > |AB|/2 (problem.hpp)
//   forbidden NAME C1 R1 C2 R2 N D W  (B1 xor B2) and |n.x - D| <= W; C1, C2, N are 3 numbers each
//   simplex I J [K [L]]               a Delaunay simplex among sites (0-based), for pruning
//   region EXPR                       the feasible region; EXPR is one of
//        inside(NAME)  outside(NAME)  not(EXPR)  and(EXPR, ...)  or(EXPR, ...)  NAME
//        (a bare NAME is a forbidden region's node)
//
// Errors name the file and line.

#include <stdexcept>
#include <string>

#include <snowglobe/solver/problem.hpp>

namespace snowglobe::solver {

class ProblemParseError : public std::runtime_error {
 public:
  ProblemParseError(const std::string& file, std::size_t line, const std::string& what);
  std::size_t line() const noexcept { return line_; }

 private:
  std::size_t line_;
};

// Parses text (file names the source in messages).
Problem parse_problem(const std::string& text, const std::string& file = "<input>");
// Reads and parses a file; throws ProblemParseError (line 0 when it cannot be opened).
Problem read_problem(const std::string& path);

}  // namespace snowglobe::solver
