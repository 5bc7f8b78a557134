// Why an estimate is what it is: GET /api/v1/cars/{car_id}/fit[?seq=N] returns the measured PSD
// of the estimated summary (the latest estimate by default) and the model's expected PSD at the
// estimate (passengers and speed; the track level refitted), over the estimator's band.
#include <cmath>
#include <nlohmann/json.hpp>

#include "common/estimate/estimator.hpp"
#include "common/util/time.hpp"
#include "server/api/api.hpp"
#include "server/api/views.hpp"

namespace paxsense::server {

using nlohmann::json;

void add_fit_routes(Router& r, ApiContext& ctx) {
  r.add("GET", "/api/v1/cars/{car_id}/fit", [&ctx](Request& req) {
    if (auto deny = require_reader(ctx, req)) return *deny;
    const std::string id = req.params["car_id"];
    auto car = ctx.store.car(id);
    if (!car) return error_response(404, "not_found", "no car '" + id + "'");
    std::optional<EstimateRow> e;
    if (auto it = req.query.find("seq"); it != req.query.end()) {
      const std::string& s = it->second;
      if (s.empty() || s.size() > 19 || s.find_first_not_of("0123456789") != std::string::npos)
        return error_response(400, "bad_parameter", "'seq' must be a non-negative integer");
      e = ctx.store.estimate(id, std::stoull(s));
    } else {
      e = ctx.store.latest_estimate(id);
    }
    if (!e) return error_response(404, "not_found", "no estimate" + std::string(req.query.count("seq") ? " for that summary" : " yet") + " for car '" + id + "'");
    auto sum = ctx.store.summary(id, e->seq);
    if (!sum) return error_response(404, "not_found", missing_summary_reason(ctx, id, e->seq));
    const PsdSummary& s = sum->summary;
    auto est = ctx.estimation.estimator_for(*car);
    const double v = e->speed_kmh / 3.6;
    double level = 0;
    est->neg_log_likelihood(s, e->passengers, v, &level);
    const std::vector<double> model = est->model_psd(s, e->passengers, v, level);
    const double df = s.fs_hz / static_cast<double>(s.nperseg);
    const auto k_lo = static_cast<std::uint32_t>(std::ceil(est->options().band_low_hz / df - 1e-9));
    json f = json::array(), measured = json::array(), m = json::array();
    for (std::size_t i = 0; i < model.size(); ++i) {
      const std::uint32_t k = k_lo + static_cast<std::uint32_t>(i);
      if (k < s.first_bin || k - s.first_bin >= s.psd.size()) continue;
      f.push_back(k * df);
      measured.push_back(s.psd[k - s.first_bin]);
      m.push_back(model[i]);
    }
    json all_f = json::array(), all_p = json::array();
    for (std::size_t i = 0; i < s.psd.size(); ++i) {
      all_f.push_back(s.frequency_hz(i));
      all_p.push_back(s.psd[i]);
    }
    return json_response(200, {{"car_id", id},
                               {"seq", e->seq},
                               {"estimate", estimate_view(*e)},
                               {"track_level", level},
                               {"band_hz", {est->options().band_low_hz, est->options().band_high_hz}},
                               {"frequency_hz", all_f},
                               {"psd", all_p},
                               {"band_frequency_hz", f},
                               {"band_psd", measured},
                               {"model_psd", m},
                               {"units", "(m/s^2)^2/Hz"}});
  });
}

}  // namespace paxsense::server
