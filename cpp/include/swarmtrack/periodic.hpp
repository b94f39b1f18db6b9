// Periodic DOFs: angles that turn freely (the global heading; any DOF a model marks periodic).
//
// Their values are never wrapped into a range: a heading that turns twice reads 4 pi and more, so that
// tracks stay continuous. What changes is every difference taken between two values: it goes the short
// way round. Both helpers return their argument itself, the same bits, when it is already within half
// a turn, so that code which never meets the wrap computes exactly what it did without them.
#pragma once

#include <cmath>

namespace swarmtrack {

constexpr double kHalfTurn = 3.14159265358979323846;
constexpr double kTurn = 2 * kHalfTurn;

// d plus the whole turns that bring it into [-pi, pi]; d itself when it is there.
inline double shortest_turn(double d) {
  return d > kHalfTurn || d < -kHalfTurn ? d - kTurn * std::round(d / kTurn) : d;
}

// value plus the whole turns that bring it within half a turn of reference; value itself when it is.
inline double near_turn(double value, double reference) {
  const double d = value - reference;
  return d > kHalfTurn || d < -kHalfTurn ? value - kTurn * std::round(d / kTurn) : value;
}

}  // namespace swarmtrack
