#pragma once
// A field problem can say how its field is generated from discrete latent variables, so that a belief
// can hold the joint posterior over the field (plugins/latent) instead of one distribution per location.
// The rover's field is such a model: every cell's initial rock type is a latent, and a cell's value is the
// rounded mean of its four neighbours' latents (or 0.0), so neighbouring cells are correlated.
//
// A problem opts in by also deriving from LatentFieldModel; the `latent_field` capability follows from that
// (core/descriptors.hpp). See core/problem_interfaces.hpp for the other interfaces a problem may offer.
#include <span>

#include "aippms/core/export.hpp"

namespace aippms {

class FieldProblem;

class AIPPMS_API LatentFieldModel {
 public:
  virtual ~LatentFieldModel();
  // The number of latents, each independent and uniform over 0 .. latent_values() - 1 a priori; 0 when this
  // instance has no such model (e.g. a rover whose rounded means are not sample types).
  virtual int latent_count() const = 0;
  virtual int latent_values() const = 0;
  // The latents a location's value depends on (empty: the value does not depend on any).
  virtual std::span<const int> latent_parents(int location) const = 0;
  // P(the location's value is value_support(location)[j] | its parents take `parent_values`, in the order of
  // latent_parents) into out[j]; out has the support's size.
  virtual void value_given_latents(int location, std::span<const int> parent_values, std::span<double> out) const = 0;
};

// The problem's latent model, or null when it has none.
AIPPMS_API const LatentFieldModel* latent_field_model(const FieldProblem& problem);

}  // namespace aippms
