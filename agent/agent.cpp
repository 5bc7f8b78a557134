#include "agent/agent.hpp"

#include <chrono>
#include <cstdio>
#include <random>
#include <thread>

#include "agent/imu/source.hpp"
#include "agent/raw_recorder.hpp"
#include "agent/spool.hpp"
#include "agent/uploader.hpp"
#include "common/summary/codec.hpp"
#include "common/summary/ride_summarizer.hpp"
#include "common/util/log_line.hpp"
#include "common/util/time.hpp"

namespace paxsense::agent {

namespace {
void log(const std::string& msg) { LogLine() << "paxsense-agent: " << msg; }
}  // namespace

struct Agent::Impl {
  AgentConfig cfg;
  AgentOptions opt;
  std::unique_ptr<Spool> spool;
  std::unique_ptr<ImuSource> source;
  std::atomic<bool> stopping{false};
  std::atomic<bool> source_done{false};
  std::atomic<bool> source_failed{false};
  std::mutex mu;
  std::condition_variable cv;
  std::size_t made = 0;
  std::atomic<double> last_sample_s{-1};
  const double started_s = monotonic_s();
  std::mutex status_mu;
  std::string failure;  // guarded by status_mu

  Health health() {
    Health h;
    h.dropped_samples = source->dropped_samples();
    h.cpu_temp_c = read_cpu_temp_c();
    std::lock_guard l(status_mu);
    const double last = last_sample_s;
    if (!failure.empty())
      h.sensor_status = "failed: " + failure;
    else if (source_done)
      h.sensor_status = "ended";
    else if (last < 0)
      h.sensor_status = monotonic_s() - started_s > 10
                            ? "no samples for " + std::to_string(static_cast<long>(monotonic_s() - started_s)) + " s"
                            : "starting";
    else if (monotonic_s() - last > 5)
      h.sensor_status = "no samples for " + std::to_string(static_cast<long>(monotonic_s() - last)) + " s";
    else
      h.sensor_status = "ok";
    return h;
  }

  void produce() {
    SummarizerOptions so;
    so.fs_hz = source->fs_hz();
    so.nperseg = static_cast<std::size_t>(cfg.nperseg);
    so.interim_every_s = cfg.interim_s;
    so.device_id = cfg.device_id;
    so.car_id = cfg.car_id;
    so.position_m = cfg.position_m;
    so.first_seq = spool->next_seq();
    so.first_ride_seq = spool->next_ride_seq();
    ImuSource* src = source.get();
    so.to_utc_ms = [src](double t) { return src->utc_ms(t); };
    RideSummarizer summarizer(so, [&](const RideOutput& o) {
      const auto wire = encode_summary(o.summary);
      // next_seq/next_ride_seq after this one, persisted with it.
      const std::uint32_t next_ride = o.summary.final ? o.summary.ride_seq + 1 : o.summary.ride_seq;
      if (!spool->append(o.summary.seq, wire, o.summary.seq + 1, next_ride)) {
        log("cannot store summary seq " + std::to_string(o.summary.seq) + ", counted as dropped (" + std::to_string(spool->drops()) +
            " in all): " + spool->last_error());
        return;
      }
      ++made;
      char what[160];
      std::snprintf(what, sizeof what, "%s summary seq %llu ride %u: %.1f s, %u averages%s, %zu bytes", o.summary.final ? "ride" : "interim",
                    static_cast<unsigned long long>(o.summary.seq), o.summary.ride_seq, o.end_s - o.start_s, o.summary.n_avg,
                    o.summary.cruise_only ? " (cruise)" : "", wire.size());
      log(what);
      cv.notify_all();
    });
    try {
      std::unique_ptr<RawRecorder> recorder;
      if (!cfg.record_dir.empty()) {
        RecorderOptions ro;
        ro.dir = cfg.record_dir;
        ro.max_file_bytes = static_cast<std::uint64_t>(cfg.record_max_file_mb * 1048576.0);
        ro.max_total_bytes = static_cast<std::uint64_t>(cfg.record_max_total_mb * 1048576.0);
        recorder = std::make_unique<RawRecorder>(ro, so.to_utc_ms);
      }
      ImuSample s;
      while (!stopping && source->read(&s)) {
        last_sample_s = monotonic_s();
        if (recorder) recorder->write(s);
        summarizer.push(s);
      }
      if (!stopping) summarizer.finish();  // end of a replay: close the last ride
    } catch (const std::exception& e) {
      log(std::string("source failed: ") + e.what());
      {
        std::lock_guard l(status_mu);
        failure = e.what();
      }
      source_failed = true;
    }
    source_done = true;
    cv.notify_all();
  }
};

Agent::Agent(const AgentConfig& cfg, const AgentOptions& opt) : impl_(std::make_unique<Impl>()) {
  impl_->cfg = cfg;
  impl_->opt = opt;
  impl_->spool = std::make_unique<Spool>(cfg.spool_dir, cfg.spool_max_records,
                                         static_cast<std::int64_t>(cfg.spool_max_mb * 1048576.0));
  impl_->source = make_source(cfg);
}

Agent::~Agent() = default;

Health Agent::health() const { return impl_->health(); }

std::string Agent::describe() const {
  const Impl& m = *impl_;
  return std::string("version ") + kAgentVersion + ", car " + m.cfg.car_id + ", device " + m.cfg.device_id + ", source " +
         m.source->describe() + ", spool " + m.cfg.spool_dir + " (" + std::to_string(m.spool->depth()) + " pending), server " +
         m.cfg.server_url;
}

void Agent::stop() {
  impl_->stopping = true;
  impl_->source->request_stop();
  impl_->cv.notify_all();
}

int Agent::run() {
  Impl& m = *impl_;
  log(describe());
  if (wall_clock_synchronized() == false)
    log("the wall clock is not synchronised (no NTP time yet?): rides are timed by it as it stands, and by the network's time once it is set");
  std::thread producer([&] { m.produce(); });
  Uploader up(m.cfg, *m.spool, kAgentVersion);
  up.set_health([&m] { return m.health(); });
  std::mt19937_64 rng(std::random_device{}());
  double backoff = m.cfg.backoff_initial_s;
  double stop_deadline = -1;
  bool last_failed = false;
  while (true) {
    if (m.stopping && stop_deadline < 0) stop_deadline = monotonic_s() + m.opt.flush_on_stop_s;
    if (stop_deadline >= 0 && monotonic_s() > stop_deadline) break;
    UploadResult r;
    try {
      r = up.upload_once();
    } catch (const std::exception& e) {
      r.kind = UploadResult::Kind::kRetry;
      r.message = e.what();
    }
    if (r.kind == UploadResult::Kind::kSent) {
      if (last_failed) log("upload recovered");
      last_failed = false;
      backoff = m.cfg.backoff_initial_s;
      if (!r.message.empty()) log(r.message);
      continue;
    }
    if (r.kind == UploadResult::Kind::kNothing) {
      if (m.source_done && (m.opt.exit_when_drained || m.stopping)) break;
      if (m.stopping) break;
      std::unique_lock l(m.mu);
      m.cv.wait_for(l, std::chrono::seconds(1));
      continue;
    }
    // Retry with exponential backoff and full jitter, at least what the server asked for.
    if (!last_failed || backoff >= m.cfg.backoff_max_s) log("upload failed, will retry: " + r.message);
    last_failed = true;
    double wait = std::uniform_real_distribution<double>(0.5 * backoff, backoff)(rng);
    wait = std::max(wait, r.retry_after_s);
    backoff = std::min(m.cfg.backoff_max_s, backoff * 2);
    if (m.stopping) break;
    std::unique_lock l(m.mu);
    m.cv.wait_for(l, std::chrono::duration<double>(wait), [&] { return m.stopping.load(); });
  }
  m.stopping = true;
  m.source->request_stop();
  producer.join();
  log("stopped: " + std::to_string(m.made) + " summaries made this run, " + std::to_string(m.spool->depth()) +
      " pending in spool, " + std::to_string(m.spool->quarantined()) + " quarantined, " + std::to_string(m.spool->drops()) +
      " dropped");
  return m.source_failed ? 1 : 0;
}

}  // namespace paxsense::agent
