#include "crvios/host/sim/ground_truth_input.hpp"

#include "crvios/host/error.hpp"
#include "crvios/host/eval/trajectory.hpp"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace crvios::sim {

namespace {

/// The bias columns (11..16) of the first data line of an ASL csv, if any.
void read_first_biases(const std::string& path, GroundTruthInput& out) {
  std::ifstream in(path);
  std::string line;
  long number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty() || line[0] == '#') continue;
    std::vector<double> values;
    std::stringstream ss(line);
    std::string field;
    while (std::getline(ss, field, ',')) {
      char* end = nullptr;
      const double v = std::strtod(field.c_str(), &end);
      if (end == field.c_str()) throw InputError::at(path, number, "expected a number, found '" + field + "'");
      values.push_back(v);
    }
    if (values.size() >= 17) {
      out.bias_gyro = Eigen::Vector3d(values[11], values[12], values[13]);
      out.bias_accel = Eigen::Vector3d(values[14], values[15], values[16]);
      if (!out.bias_gyro->allFinite() || !out.bias_accel->allFinite())
        throw InputError::at(path, number, "bias columns must be finite numbers");
    }
    return;
  }
}

}  // namespace

std::vector<double> GroundTruthInput::times_s() const {
  std::vector<double> t(t_ns.size());
  for (size_t k = 0; k < t_ns.size(); ++k) t[k] = static_cast<double>(t_ns[k] - t_ns.front()) * 1e-9;
  return t;
}

GroundTruthInput read_ground_truth_input(const std::string& path) {
  GroundTruthInput out;
  out.path = path;
  const eval::TrajectoryFormat format = eval::detect_trajectory_format(path);
  const eval::Trajectory poses = eval::read_trajectory(path, format);
  for (const auto& pose : poses) {
    out.t_ns.push_back(pose.t_ns);
    out.p_w_b.push_back(pose.p);
    out.q_w_b.push_back(pose.q.normalized());
  }
  if (out.t_ns.size() < 2 || out.t_ns.back() - out.t_ns.front() < 2'000'000'000)
    throw InputError(path + ": a ground-truth trajectory of at least 2 s is needed to simulate from");
  // A gap makes the spline invent motion; the Vicon files have none.
  for (size_t k = 1; k < out.t_ns.size(); ++k)
    if (out.t_ns[k] - out.t_ns[k - 1] > 200'000'000)
      throw InputError(path + ": gap of " + std::to_string((out.t_ns[k] - out.t_ns[k - 1]) / 1'000'000) +
                       " ms between poses " + std::to_string(k - 1) + " and " + std::to_string(k) +
                       "; the simulator needs poses at least every 200 ms");
  if (format == eval::TrajectoryFormat::EurocCsv) read_first_biases(path, out);
  return out;
}

core::Trajectory fit_ground_truth(const GroundTruthInput& input, const core::FitOptions& options, core::FitReport* report) {
  return core::fit_trajectory(input.times_s(), input.p_w_b, input.q_w_b, options, report);
}

}  // namespace crvios::sim
