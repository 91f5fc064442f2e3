// types.h - small value types shared by the sim API (no Eigen in public headers except gmm.h).
#pragma once
#include <cmath>

namespace sim {

/// 2-D vector in world units (metres) unless stated otherwise.
struct Vec2 {
  double x = 0, y = 0;
  Vec2() = default;
  constexpr Vec2(double x_, double y_) : x(x_), y(y_) {}
  Vec2 operator+(Vec2 o) const { return {x + o.x, y + o.y}; }
  Vec2 operator-(Vec2 o) const { return {x - o.x, y - o.y}; }
  Vec2 operator*(double s) const { return {x * s, y * s}; }
  Vec2 operator/(double s) const { return {x / s, y / s}; }
  Vec2& operator+=(Vec2 o) {
    x += o.x;
    y += o.y;
    return *this;
  }
  Vec2& operator-=(Vec2 o) {
    x -= o.x;
    y -= o.y;
    return *this;
  }
  Vec2& operator*=(double s) {
    x *= s;
    y *= s;
    return *this;
  }
  bool operator==(const Vec2&) const = default;
};
inline double dot(Vec2 a, Vec2 b) {
  return a.x * b.x + a.y * b.y;
}
inline double cross(Vec2 a, Vec2 b) {
  return a.x * b.y - a.y * b.x;
}
inline double length(Vec2 a) {
  return std::sqrt(dot(a, a));
}
inline double length_sq(Vec2 a) {
  return dot(a, a);
}
inline bool is_finite(Vec2 a) {
  return std::isfinite(a.x) && std::isfinite(a.y);
}

/// Symmetric 2x2 matrix [[xx, xy], [xy, yy]] (covariances, in units^2).
struct Mat2 {
  double xx = 1, xy = 0, yy = 1;
  double det() const { return xx * yy - xy * xy; }
  double trace() const { return xx + yy; }
  Vec2 mul(Vec2 v) const { return {xx * v.x + xy * v.y, xy * v.x + yy * v.y}; }
  bool operator==(const Mat2&) const = default;
};

/// A 2-D Gaussian: mean and covariance.
struct Gaussian2 {
  Vec2 mean;
  Mat2 cov;
};

}  // namespace sim
