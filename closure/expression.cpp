#include "closure/expression.hpp"

#include <cctype>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace forceline::closure {

struct Expression::Node {
  enum class Kind { number, variable, unary_minus, add, sub, mul, div, pow, func1, func2 };
  Kind kind = Kind::number;
  double value = 0;
  int variable = 0;  // index into Variables, in declaration order
  double (*f1)(double) = nullptr;
  double (*f2)(double, double) = nullptr;
  std::shared_ptr<const Node> a, b;
};

namespace {

using NodePtr = std::shared_ptr<const Expression::Node>;
using Kind = Expression::Node::Kind;

double fmin2(double a, double b) {
  return std::fmin(a, b);
}
double fmax2(double a, double b) {
  return std::fmax(a, b);
}
double pow2(double a, double b) {
  return std::pow(a, b);
}
double sinh1(double a) {
  return std::sinh(a);
}
double cosh1(double a) {
  return std::cosh(a);
}
double tanh1(double a) {
  return std::tanh(a);
}
double exp1(double a) {
  return std::exp(a);
}
double log1(double a) {
  return std::log(a);
}
double sqrt1(double a) {
  return std::sqrt(a);
}
double abs1(double a) {
  return std::fabs(a);
}
double sin1(double a) {
  return std::sin(a);
}
double cos1(double a) {
  return std::cos(a);
}

// Recursive descent over: expr := term (('+'|'-') term)*; term := unary (('*'|'/') unary)*;
// unary := '-' unary | power; power := primary ('^' unary)?.
class Parser {
 public:
  explicit Parser(const std::string& s) : s_(s) {}

  NodePtr parse() {
    NodePtr n = expr();
    skip();
    if (i_ != s_.size()) fail("unexpected '" + std::string(1, s_[i_]) + "'");
    return n;
  }

 private:
  const std::string& s_;
  std::size_t i_ = 0;

  [[noreturn]] void fail(const std::string& what) const {
    throw std::invalid_argument("expression \"" + s_ + "\", column " + std::to_string(i_ + 1) +
                                ": " + what);
  }
  void skip() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  bool accept(char c) {
    skip();
    if (i_ < s_.size() && s_[i_] == c) {
      ++i_;
      return true;
    }
    return false;
  }
  static NodePtr make(Kind k, NodePtr a = nullptr, NodePtr b = nullptr) {
    auto n = std::make_shared<Expression::Node>();
    n->kind = k;
    n->a = std::move(a);
    n->b = std::move(b);
    return n;
  }
  NodePtr expr() {
    NodePtr n = term();
    for (;;) {
      if (accept('+')) {
        n = make(Kind::add, n, term());
      } else if (accept('-')) {
        n = make(Kind::sub, n, term());
      } else {
        return n;
      }
    }
  }
  NodePtr term() {
    NodePtr n = unary();
    for (;;) {
      if (accept('*')) {
        n = make(Kind::mul, n, unary());
      } else if (accept('/')) {
        n = make(Kind::div, n, unary());
      } else {
        return n;
      }
    }
  }
  NodePtr unary() {
    if (accept('-')) return make(Kind::unary_minus, unary());
    if (accept('+')) return unary();
    return power();
  }
  NodePtr power() {
    NodePtr n = primary();
    if (accept('^')) return make(Kind::pow, n, unary());  // right associative; 2^-1 allowed
    return n;
  }
  NodePtr primary() {
    skip();
    if (i_ >= s_.size()) fail("unexpected end");
    const char c = s_[i_];
    if (accept('(')) {
      NodePtr n = expr();
      if (!accept(')')) fail("expected ')'");
      return n;
    }
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') {
      const char* begin = s_.c_str() + i_;
      char* end = nullptr;
      const double v = std::strtod(begin, &end);
      if (end == begin) fail("bad number");
      i_ += static_cast<std::size_t>(end - begin);
      auto n = std::make_shared<Expression::Node>();
      n->kind = Kind::number;
      n->value = v;
      return n;
    }
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      const std::size_t start = i_;
      while (i_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[i_])) || s_[i_] == '_'))
        ++i_;
      const std::string name = s_.substr(start, i_ - start);
      static const char* const vars[] = {"x", "z", "R", "Rz", "H"};
      for (int k = 0; k < 5; ++k) {
        if (name == vars[k]) {
          auto n = std::make_shared<Expression::Node>();
          n->kind = Kind::variable;
          n->variable = k;
          return n;
        }
      }
      if (name == "r") {
        auto n = std::make_shared<Expression::Node>();
        n->kind = Kind::variable;
        n->variable = 0;
        return n;
      }
      struct F1 {
        const char* name;
        double (*f)(double);
      };
      static const F1 f1s[] = {{"sinh", sinh1}, {"cosh", cosh1}, {"tanh", tanh1},
                               {"exp", exp1},   {"log", log1},   {"sqrt", sqrt1},
                               {"abs", abs1},   {"sin", sin1},   {"cos", cos1}};
      struct F2 {
        const char* name;
        double (*f)(double, double);
      };
      static const F2 f2s[] = {{"pow", pow2}, {"min", fmin2}, {"max", fmax2}};
      for (const auto& f : f1s) {
        if (name != f.name) continue;
        if (!accept('(')) fail("expected '(' after " + name);
        auto n = std::make_shared<Expression::Node>();
        n->kind = Kind::func1;
        n->f1 = f.f;
        n->a = expr();
        if (!accept(')')) fail("expected ')' closing " + name);
        return n;
      }
      for (const auto& f : f2s) {
        if (name != f.name) continue;
        if (!accept('(')) fail("expected '(' after " + name);
        auto n = std::make_shared<Expression::Node>();
        n->kind = Kind::func2;
        n->f2 = f.f;
        n->a = expr();
        if (!accept(',')) fail("expected ',' in " + name);
        n->b = expr();
        if (!accept(')')) fail("expected ')' closing " + name);
        return n;
      }
      i_ = start;
      fail("unknown name '" + name + "' (variables: x r z R Rz H)");
    }
    fail("unexpected '" + std::string(1, c) + "'");
  }
};

double eval(const Expression::Node& n, const double* vars) {
  switch (n.kind) {
    case Kind::number:
      return n.value;
    case Kind::variable:
      return vars[n.variable];
    case Kind::unary_minus:
      return -eval(*n.a, vars);
    case Kind::add:
      return eval(*n.a, vars) + eval(*n.b, vars);
    case Kind::sub:
      return eval(*n.a, vars) - eval(*n.b, vars);
    case Kind::mul:
      return eval(*n.a, vars) * eval(*n.b, vars);
    case Kind::div:
      return eval(*n.a, vars) / eval(*n.b, vars);
    case Kind::pow:
      return std::pow(eval(*n.a, vars), eval(*n.b, vars));
    case Kind::func1:
      return n.f1(eval(*n.a, vars));
    case Kind::func2:
      return n.f2(eval(*n.a, vars), eval(*n.b, vars));
  }
  return 0;
}

}  // namespace

Expression::Expression(const std::string& text) : text_(text), root_(Parser(text_).parse()) {}
Expression::~Expression() = default;
Expression::Expression(const Expression&) = default;
Expression& Expression::operator=(const Expression&) = default;
Expression::Expression(Expression&&) noexcept = default;
Expression& Expression::operator=(Expression&&) noexcept = default;

double Expression::operator()(const Variables& v) const {
  const double vars[5] = {v.x, v.z, v.R, v.Rz, v.H};
  return eval(*root_, vars);
}

}  // namespace forceline::closure
