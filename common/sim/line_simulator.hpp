#pragma once
// The ride simulator: one car running a Line, sample by sample, as its IMU would record it.
//
// Timeline: dwell, ride 1, dwell, ride 2, …, dwell. Each ride follows a speed profile of
// constant traction (accel_mps2) up to the cruise speed, cruise, constant braking to a stop at
// the segment's end (triangular when the segment is too short to reach cruise). The four
// wheelsets sample the segment's track profile (TrackProfile, seeded by segment_seed: every
// trip over a segment sees the same track) at their own positions; the half-car is stepped
// with the exact first-order-hold discretisation of DiscreteHalfCar at substeps × the output
// rate, and sampled at the output rate.
// The load changes only at stations (the model is rebuilt there, the state carries over).
// While stopped, doors slam when they open and close and boarding passengers' footfalls push
// the floor, so the segmenter is tested against a realistic quiet.
//
// Output per sample: time, specific force in g on x (along track, forward; traction, braking
// and pitch tilt), y (noise only) and z (vertical, +1 g), gyro in dps (pitch on y), through the
// IMU model. Deterministic for given inputs and seed. Not thread-safe.

#include <cstdint>
#include <memory>
#include <vector>

#include "common/io/imu_sample.hpp"
#include "common/sim/imu_model.hpp"
#include "common/sim/line.hpp"
#include "common/vehicle/car_class.hpp"

namespace paxsense::sim {

struct SimOptions {
  double fs_hz = 100.0;
  double sensor_x_m = 0.0;        // sensor position from the body centre, + towards the front
  ImuModelOptions imu;
  std::uint64_t seed = 1;         // IMU noise and dwell disturbances
  bool dwell_disturbances = true; // door slams and footfalls while stopped
  double start_time_s = 0.0;      // time of the first sample
  int substeps = 4;               // dynamics steps per output sample (the hold of the wheel
                                  // inputs between steps attenuates by sinc²(f·h/substeps))
};

// What really happened on one ride (for tests and benchmarks).
struct RideTruth {
  double start_s = 0;         // the car starts to move
  double end_s = 0;           // the car is stopped again
  double cruise_start_s = 0;  // cruise speed reached (== peak time for a triangular profile)
  double cruise_end_s = 0;    // braking begins
  double cruise_mps = 0;      // cruise (or peak) speed
  int passengers = 0;
  int track_class = 0;
  double length_m = 0;
};

class LineSimulator {
 public:
  // Throws std::invalid_argument for a car class the simulator cannot run (two_dof) or bad options.
  LineSimulator(const CarClass& car, const Line& line, const SimOptions& opt);
  ~LineSimulator();
  LineSimulator(const LineSimulator&) = delete;
  LineSimulator& operator=(const LineSimulator&) = delete;

  // Produces the next sample; false once the last dwell is over.
  bool next(ImuSample* out);

  const std::vector<RideTruth>& truth() const { return truth_; }
  double duration_s() const { return duration_; }
  std::size_t samples_total() const { return total_; }

 private:
  struct State;
  std::vector<RideTruth> truth_;
  double duration_ = 0;
  std::size_t total_ = 0;
  std::unique_ptr<State> st_;
};

}  // namespace paxsense::sim
