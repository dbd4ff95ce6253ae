#pragma once
// Private to the acoustics module: the implementations behind
// make_field_reconstructor() (field_reconstructor.hpp).
#include <memory>

#include "metrobot/acoustics/field_reconstructor.hpp"

namespace metrobot::acoustics::detail {

/// Spherical-wave expansion (reconstruction.hpp).
std::unique_ptr<FieldReconstructor> make_expansion_reconstructor(const FieldReconstructorOptions& options);
/// Equivalent sources (reconstruction.hpp).
std::unique_ptr<FieldReconstructor> make_equivalent_source_reconstructor(const FieldReconstructorOptions& options);
/// Indirect BEM, single or combined layer (bem.hpp); reads the mesh.
std::unique_ptr<FieldReconstructor> make_bem_reconstructor(const FieldReconstructorOptions& options);

}  // namespace metrobot::acoustics::detail
