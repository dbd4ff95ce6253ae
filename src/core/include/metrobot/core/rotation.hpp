#pragma once
// Checks that a matrix read from a file is a rotation (shared by the readers
// of poses, frames and hand-eye results).
#include "metrobot/core/geometry.hpp"

namespace metrobot {

/// |R^T R - I| (Frobenius): how far R is from orthonormal.
double orthonormality_error(const Mat3& R);
/// True when R is a proper rotation: finite, |R^T R - I| <= tol and det R > 0.
bool is_rotation(const Mat3& R, double tol = 1e-6);

}  // namespace metrobot
