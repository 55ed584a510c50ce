#include <snowglobe/solver/problem_io.hpp>

#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

namespace snowglobe::solver {

ProblemParseError::ProblemParseError(const std::string& file, std::size_t line, const std::string& what)
    : std::runtime_error(file + ":" + std::to_string(line) + ": " + what), line_(line) {}

namespace {

class Parser {
 public:
  Parser(const std::string& file) : file_(file) {}

  void statement(const std::string& raw, std::size_t line) {
    line_ = line;
    std::string text = raw.substr(0, raw.find('#'));
    std::istringstream in(text);
    std::string word;
    if (!(in >> word)) return;
    std::vector<std::string> args;
    for (std::string a; in >> a;) args.push_back(a);
    if (word == "site") {
      need(args, 3, "site X Y Z");
      if (!p_.weighted_planes().empty()) fail("a problem has sites or weighted planes, not both");
      p_.add_site({number(args[0]), number(args[1]), number(args[2])});
    } else if (word == "plane") {
      need(args, 5, "plane NX NY NZ D W");
      const Vec3 n{number(args[0]), number(args[1]), number(args[2])};
      if (n[0] == 0 && n[1] == 0 && n[2] == 0) fail("plane normal is zero");
      const double w = number(args[4]);
      if (!(w > 0)) fail("plane weight must be positive, got " + args[4]);
      if (!p_.sites().empty()) fail("a problem has sites or weighted planes, not both");
      p_.add_weighted_plane(n, number(args[3]), w);
    } else if (word == "ball") {
      need(args, 5, "ball NAME CX CY CZ R");
      const double r = number(args[4]);
      if (!(r > 0)) fail("ball radius must be positive, got " + args[4]);
      name_primitive(args[0], p_.add_ball({number(args[1]), number(args[2]), number(args[3])}, r));
    } else if (word == "halfspace") {
      need(args, 5, "halfspace NAME NX NY NZ D");
      const Vec3 n{number(args[1]), number(args[2]), number(args[3])};
      if (n[0] == 0 && n[1] == 0 && n[2] == 0) fail("halfspace normal is zero");
      name_primitive(args[0], p_.add_halfspace(n, number(args[4])));
    } else if (word == "torus") {
      need(args, 8, "torus NAME AX AY AZ BX BY BZ R");
      double v[7];
      for (int i = 0; i < 7; ++i) v[i] = number(args[static_cast<std::size_t>(i) + 1]);
      try {
        name_primitive(args[0], p_.add_spindle_torus({v[0], v[1], v[2]}, {v[3], v[4], v[5]}, v[6]));
      } catch (const std::invalid_argument& e) {
        fail(e.what());
      }
    } else if (word == "forbidden") {
      need(args, 14, "forbidden NAME C1X C1Y C1Z R1 C2X C2Y C2Z R2 NX NY NZ D W");
      double v[13];
      for (int i = 0; i < 13; ++i) v[i] = number(args[static_cast<std::size_t>(i) + 1]);
      if (!(v[3] > 0) || !(v[7] > 0)) fail("forbidden-region radii must be positive");
      if (v[8] == 0 && v[9] == 0 && v[10] == 0) fail("forbidden-region slab normal is zero");
      if (!(v[12] >= 0)) fail("slab half-width must be nonnegative");
      if (nodes_.count(args[0]) || primitives_.count(args[0])) fail("name '" + args[0] + "' is already defined");
      nodes_[args[0]] = p_.forbidden_region({v[0], v[1], v[2]}, v[3], {v[4], v[5], v[6]}, v[7], {v[8], v[9], v[10]},
                                            v[11], v[12]);
    } else if (word == "simplex") {
      if (args.size() < 2 || args.size() > 4) fail("simplex needs 2 to 4 site indices");
      std::vector<int> s;
      for (const std::string& a : args) {
        const double x = number(a);
        if (x != std::floor(x) || x < 0 || x >= static_cast<double>(p_.sites().size()))
          fail("simplex index '" + a + "' is not a site defined above");
        s.push_back(static_cast<int>(x));
      }
      p_.add_delaunay_simplex(s);
    } else if (word == "region") {
      if (region_set_) fail("region is given twice");
      const std::string expr = text.substr(text.find("region") + 6);
      pos_ = 0;
      depth_ = 0;
      expr_ = expr;
      int root = -1;
      try {
        root = expression();
      } catch (const std::invalid_argument& e) {  // the Problem's depth check (forbidden regions are 3 deep)
        fail(e.what());
      }
      skip_space();
      if (pos_ != expr_.size()) fail("unexpected '" + expr_.substr(pos_) + "' after the region expression");
      p_.set_feasible_region(root);
      region_set_ = true;
    } else {
      fail("unknown statement '" + word + "'");
    }
  }

  Problem finish() {
    if (p_.sites().empty() && p_.weighted_planes().empty()) fail("no site or plane given");
    if (!region_set_) fail("no region given");
    return std::move(p_);
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw ProblemParseError(file_, line_, what); }
  void need(const std::vector<std::string>& args, std::size_t n, const char* form) const {
    if (args.size() != n) fail(std::string("expected '") + form + "', found " + std::to_string(args.size()) + " arguments");
  }
  double number(const std::string& s) const {
    double x = 0;
    const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), x);
    if (ec != std::errc() || ptr != s.data() + s.size() || !std::isfinite(x)) fail("'" + s + "' is not a finite number");
    return x;
  }
  void name_primitive(const std::string& name, int id) {
    if (nodes_.count(name) || primitives_.count(name)) fail("name '" + name + "' is already defined");
    primitives_[name] = id;
  }

  // Recursive descent over EXPR.
  void skip_space() {
    while (pos_ < expr_.size() && std::isspace(static_cast<unsigned char>(expr_[pos_]))) ++pos_;
  }
  std::string identifier() {
    skip_space();
    const std::size_t start = pos_;
    while (pos_ < expr_.size() && (std::isalnum(static_cast<unsigned char>(expr_[pos_])) || expr_[pos_] == '_' || expr_[pos_] == '-')) ++pos_;
    if (start == pos_) fail("expected a name in the region expression at '" + expr_.substr(start) + "'");
    return expr_.substr(start, pos_ - start);
  }
  void expect(char c) {
    skip_space();
    if (pos_ >= expr_.size() || expr_[pos_] != c) fail(std::string("expected '") + c + "' in the region expression");
    ++pos_;
  }
  int expression() {
    // (The recursion's own guard: the Problem checks the depth only once the children
    // exist, and 100,000 levels overflowed the stack first.)
    struct Nest {
      int& depth;
      explicit Nest(int& d) : depth(++d) {}
      ~Nest() { --depth; }
    } nest(depth_);
    if (depth_ > Problem::kMaxFormulaDepth)
      fail("the region expression is nested deeper than " + std::to_string(Problem::kMaxFormulaDepth) + " levels");
    const std::string id = identifier();
    skip_space();
    const bool call = pos_ < expr_.size() && expr_[pos_] == '(';
    if (!call) {
      if (auto it = nodes_.find(id); it != nodes_.end()) return it->second;
      fail("'" + id + "' is not a forbidden region (primitives need inside(...) or outside(...))");
    }
    expect('(');
    if (id == "inside" || id == "outside") {
      const std::string name = identifier();
      expect(')');
      const auto it = primitives_.find(name);
      if (it == primitives_.end()) fail("'" + name + "' is not a ball, halfspace or torus defined above");
      return id == "inside" ? p_.inside(it->second) : p_.outside(it->second);
    }
    std::vector<int> children{expression()};
    for (skip_space(); pos_ < expr_.size() && expr_[pos_] == ','; skip_space()) {
      ++pos_;
      children.push_back(expression());
    }
    expect(')');
    if (id == "not") {
      if (children.size() != 1) fail("not(...) takes one expression");
      return p_.negation(children[0]);
    }
    if (id == "and") return p_.all_of(children);
    if (id == "or") return p_.any_of(children);
    fail("unknown operator '" + id + "' (inside, outside, not, and, or)");
  }

  std::string file_;
  std::size_t line_ = 0;
  Problem p_;
  std::map<std::string, int> primitives_, nodes_;
  bool region_set_ = false;
  std::string expr_;
  std::size_t pos_ = 0;
  int depth_ = 0;  // expression()'s nesting
};

}  // namespace

Problem parse_problem(const std::string& text, const std::string& file) {
  Parser parser(file);
  std::istringstream in(text);
  std::string line;
  std::size_t n = 0;
  while (std::getline(in, line)) parser.statement(line, ++n);
  return parser.finish();
}

Problem read_problem(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ProblemParseError(path, 0, "cannot open the file");
  std::ostringstream s;
  s << in.rdbuf();
  return parse_problem(s.str(), path);
}

}  // namespace snowglobe::solver
