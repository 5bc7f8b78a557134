// paxsense figures: the source report's model figures, recomputed with the corrected models.
#include <cmath>
#include <filesystem>
#include <iostream>

#include "common/track/track_psd.hpp"
#include "common/vehicle/half_car.hpp"
#include "common/vehicle/two_dof.hpp"
#include "tools/cli.hpp"
#include "tools/svg_plot.hpp"

namespace paxsense::cli {

namespace {
std::vector<double> logspace(double a, double b, int n) {
  std::vector<double> v(n);
  for (int i = 0; i < n; ++i) v[i] = a * std::pow(b / a, static_cast<double>(i) / (n - 1));
  return v;
}
double mode_hz(const vehicle::HalfCarModel& m, const std::string& name) {
  for (const auto& md : m.modes())
    if (md.name == name) return md.frequency_hz;
  return NAN;
}
}  // namespace

int run_figures(int argc, char** argv) {
  Flags f("paxsense figures --out DIR", "Writes SVG figures of the models: 2-DOF transfer functions, |H(f0)| against passengers, FRA track\n"
                                         "PSDs, half-car acceleration PSDs at the centre and above a bogie, and mode frequencies against\n"
                                         "passengers for steel and air springs.");
  f.value("out", "DIR", "output directory").value("speed-kmh", "V", "speed for the half-car PSDs", "50").value("track-class", "C", "FRA class for the half-car PSDs", "4");
  if (!parse_or_help(f, argc, argv)) return 0;
  if (!f.has("out")) throw UsageError("--out DIR is required");
  const std::filesystem::path dir = f.get("out");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw UsageError("cannot create '" + dir.string() + "': " + ec.message());
  double v = 0;
  int cls = 0;
  try {
    v = f.number("speed-kmh", 50) / 3.6;
    cls = static_cast<int>(f.integer("track-class", 4));
    track::fra_av_m2_rad(cls);
  } catch (const std::exception& e) {
    throw UsageError(e.what());
  }
  const CarClass two = builtin_car_class("two-dof-report"), steel = builtin_car_class("metro-zhou2009"),
                 air = builtin_car_class("metro-zhou2009-air");
  std::vector<std::string> written;
  auto save = [&](const Plot& p, const std::string& name) {
    p.save((dir / name).string());
    written.push_back(name);
  };

  {
    Plot p{"2-DOF quarter car: carbody / track transfer function", "frequency (Hz)", "|Z_carbody / Z_track|", true, true, {}};
    for (int n : {0, 50, 100, 150, 200, 250}) {
      vehicle::TwoDofModel m(two, n);
      Series s{std::to_string(n) + " passengers", logspace(0.1, 10, 400), {}};
      for (double x : s.x) s.y.push_back(std::abs(m.transfer(x)));
      p.series.push_back(s);
    }
    save(p, "two_dof_transfer.svg");
  }
  {
    Plot p{"2-DOF: |H(f0)| against passengers", "passengers", "|H(f0)|", false, false, {}};
    for (double f0 : {0.8, 1.0, 1.2, 1.5}) {
      Series s{"f0 = " + std::to_string(f0).substr(0, 3) + " Hz", {}, {}};
      for (int n = 0; n <= 300; n += 5) {
        s.x.push_back(n);
        s.y.push_back(std::abs(vehicle::TwoDofModel(two, n).transfer(f0)));
      }
      p.series.push_back(s);
    }
    save(p, "two_dof_vs_passengers.svg");
  }
  {
    Plot p{"FRA vertical track irregularity (with low cut-off)", "spatial frequency (rad/m)", "PSD (m^2 / (rad/m))", true, true, {}};
    for (int c = 1; c <= 6; ++c) {
      const auto t = track::TrackSpectrum::fra(c);
      Series s{"class " + std::to_string(c), logspace(0.01, 25, 300), {}};
      for (double w : s.x) s.y.push_back(t.spatial(w));
      p.series.push_back(s);
    }
    save(p, "track_psd.svg");
  }
  const auto t = track::TrackSpectrum::fra(cls);
  for (const auto& [x, name, title] : {std::tuple{0.0, "half_car_psd_centre.svg", "at the centre"},
                                       std::tuple{steel.bogie_half_distance_m, "half_car_psd_bogie.svg", "above bogie 1"}}) {
    Plot p{std::string("Half car: vertical acceleration PSD, ") + title, "frequency (Hz)", "PSD ((m/s^2)^2 / Hz)", false, true, {}};
    for (int n : {0, 50, 100, 150, 200, 250}) {
      vehicle::HalfCarModel m(steel, n);
      Series s{std::to_string(n) + " passengers", {}, {}};
      for (double fr = 0.3; fr <= 30; fr += 0.05) {
        s.x.push_back(fr);
        s.y.push_back(m.acceleration_psd(fr, x, v, t));
      }
      p.series.push_back(s);
    }
    p.title += " (" + std::to_string(static_cast<int>(std::lround(v * 3.6))) + " km/h, FRA class " + std::to_string(cls) + ")";
    save(p, name);
  }
  for (const auto& [file, title, m1, m2] :
       {std::tuple{"modes_rigid_vs_passengers.svg", "Rigid carbody modes against passengers", "carbody bounce", "carbody pitch"},
        std::tuple{"modes_bending_vs_passengers.svg", "First bending modes against passengers", "carbody bending 1", "carbody bending 2"}}) {
    Plot p{title, "passengers", "frequency (Hz)", false, false, {}};
    Series a{std::string(m1) + ", steel", {}, {}}, b{std::string(m1) + ", air", {}, {}}, c{std::string(m2) + ", steel", {}, {}},
        d{std::string(m2) + ", air", {}, {}};
    for (int n = 0; n <= 300; n += 10) {
      vehicle::HalfCarModel ms(steel, n), ma(air, n);
      for (auto* s : {&a, &b, &c, &d}) s->x.push_back(n);
      a.y.push_back(mode_hz(ms, m1));
      b.y.push_back(mode_hz(ma, m1));
      c.y.push_back(mode_hz(ms, m2));
      d.y.push_back(mode_hz(ma, m2));
    }
    p.series = {a, b, c, d};
    save(p, file);
  }
  for (const auto& w : written) std::cout << (dir / w).string() << "\n";
  return 0;
}

}  // namespace paxsense::cli
