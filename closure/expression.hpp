#pragma once
// A small arithmetic expression language for drift and diffusivity fields given in JSON:
// numbers, + - * / ^ (right associative), unary minus, parentheses, the variables
// x r z R Rz H (r is an alias of x: the lateral coordinate), and the functions
// sinh cosh tanh exp log sqrt abs sin cos (one argument) and pow min max (two).
#include <memory>
#include <string>

namespace forceline::closure {

// The values an expression may read. x is the lateral coordinate (x or r), z the depth below
// the free surface, R the geometry's radius or half-width, Rz the lateral extent of the
// material at depth z (the pile radius at z), H the depth of the base.
struct Variables {
  double x = 0, z = 0, R = 0, Rz = 0, H = 0;
};

class Expression {
 public:
  // Throws std::invalid_argument naming the position of the first error.
  explicit Expression(const std::string& text);
  ~Expression();
  Expression(const Expression&);
  Expression& operator=(const Expression&);
  Expression(Expression&&) noexcept;
  Expression& operator=(Expression&&) noexcept;

  double operator()(const Variables& v) const;
  const std::string& text() const { return text_; }

  struct Node;

 private:
  std::string text_;
  std::shared_ptr<const Node> root_;
};

}  // namespace forceline::closure
