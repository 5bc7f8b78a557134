#pragma once
// Vertical track-irregularity spectra.
//
// FRA vertical profile, in the k·A_v form (Berawi; as used in the source report):
//   S(Ω) = k · A_v · Ω_c² / ((Ω² + Ω_r²) (Ω² + Ω_c²))      [m² / (rad/m)], one-sided in Ω
// with Ω the spatial angular frequency in rad/m, k = 0.25, Ω_c = 0.8245 rad/m and A_v by FRA
// class 1–6 (1.2107, 1.0181, 0.6816, 0.5376, 0.2095, 0.0339 cm²·rad/m; ×1e-4 to m²·rad/m).
// Ω_r = 0 gives the plain FRA form k·A_v·Ω_c²/(Ω²(Ω²+Ω_c²)), which diverges at low Ω;
// the report's form uses the low cut-off Ω_r = 0.0206 rad/m (the default here).
//
// At speed V (m/s) a wavenumber Ω is heard at ω = V·Ω rad/s, so the time-domain PSD of the
// displacement under a wheel is S_ω(ω) = S(ω/V)/V [m²/(rad/s)] and in Hz S_f(f) = 2π·S_ω(2πf)
// [m²/Hz] (one-sided).
//
// Realisations use wavelengths 1.524–304.8 m (Ω 0.0206–4.123 rad/m), the FRA range.

namespace paxsense::track {

inline constexpr double kOmegaC = 0.8245;      // rad/m
inline constexpr double kOmegaR = 0.0206;      // rad/m
inline constexpr double kK = 0.25;
inline constexpr double kMinWavelengthM = 1.524;
inline constexpr double kMaxWavelengthM = 304.8;

// A_v of FRA class 1–6 in m²·rad/m. Throws std::invalid_argument outside 1–6.
double fra_av_m2_rad(int track_class);

struct TrackSpectrum {
  double av_m2_rad = 0.0;   // A_v in m²·rad/m
  double omega_c = kOmegaC; // rad/m
  double omega_r = kOmegaR; // rad/m; 0 for the plain FRA form
  double k = kK;

  static TrackSpectrum fra(int track_class, bool low_cutoff = true);
  // Spatial PSD S(Ω), m²/(rad/m).
  double spatial(double omega_rad_per_m) const;
  // Time-domain PSD of the displacement seen at speed V, in m²/Hz at frequency f (Hz).
  double temporal_hz(double f_hz, double speed_mps) const;
};

}  // namespace paxsense::track
