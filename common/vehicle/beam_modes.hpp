#pragma once
// Free–free Euler–Bernoulli beam modes (the carbody's flexible modes).
//
// For a uniform beam of length L with free ends, the i-th flexible mode (i = 1, 2, …; the
// source report numbers them 3, 4, … after bounce and pitch) has λ_i = β_i·L, the i-th positive
// root of cosh λ · cos λ = 1 (4.7300, 7.8532, 10.9956, …), and shape, with ξ ∈ [0, L] from end 1,
//   Y_i(ξ) = cosh β_i ξ + cos β_i ξ − σ_i (sinh β_i ξ + sin β_i ξ),
//   σ_i = (cosh λ_i − cos λ_i) / (sinh λ_i − sin λ_i),
// normalised so that ∫₀ᴸ Y_i² dξ = L (so the modal mass is the beam's mass). Natural frequency
// ω_i = β_i² √(EI/ρA); with Kelvin–Voigt internal damping μI the damping ratio is ω_i μI / (2 EI).

namespace paxsense::vehicle {

// λ_i for i ≥ 1 (Newton on cosh λ cos λ − 1 from (i + ½)π).
double free_free_lambda(int i);

struct BeamMode {
  double beta = 0.0;   // 1/m
  double sigma = 0.0;
  // Shape and slope at ξ (m from end 1).
  double shape(double xi_m) const;
  double slope(double xi_m) const;
};

BeamMode free_free_mode(int i, double length_m);

}  // namespace paxsense::vehicle
