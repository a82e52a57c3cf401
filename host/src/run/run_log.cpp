#include "crvios/host/run/run_log.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include <unistd.h>

#include "crvios/host/error.hpp"
#include "crvios/host/number_text.hpp"

namespace crvios::run {

namespace fs = std::filesystem;

std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

const std::vector<std::string>& frame_log_leading_columns() {
  static const std::vector<std::string> columns = {
      "t_ns",           "frame_index",      "outcome",          "reason",        "status",
      "features_detected", "features_tracked", "features_stereo", "features_used", "window_states",
      "iterations",     "frontend_ns",      "backend_ns",       "frame_cpu_ns",  "kappa_f",
      "kappa_p"};
  return columns;
}

const std::vector<std::string>& frame_log_trailing_columns() {
  static const std::vector<std::string> columns = {"changes",     "chi",        "process_usage", "stress_active",
                                                   "queue_depth", "latency_ns", "diagnostics", "restart",
                                                   "pose_first"};
  return columns;
}

LineFile::LineFile(const fs::path& path) : path_(path) {
  file_ = std::fopen(path.c_str(), "w");
  if (file_ == nullptr) throw InputError(path.string() + ": cannot create (" + std::strerror(errno) + ")");
}

LineFile::~LineFile() {
  if (file_ != nullptr) std::fclose(file_);
}

void LineFile::write_line(const std::string& line) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!failure_.empty()) throw OutputError(failure_);
  if (std::fputs(line.c_str(), file_) >= 0 && std::fputc('\n', file_) != EOF && std::fflush(file_) == 0) {
    whole_bytes_ = std::ftell(file_);
    ++lines_;
    return;
  }
  failure_ = path_.string() + ": write failed (" + std::strerror(errno) + ") after " + std::to_string(lines_) +
             " complete lines";
  // Part of the line may have reached the file, and stdio may still hold
  // the rest: drop the buffer, then cut the file back to its last whole line.
  std::fclose(file_);
  file_ = nullptr;
  if (::truncate(path_.c_str(), whole_bytes_) != 0)
    failure_ += "; could not cut the partial line off (" + std::string(std::strerror(errno)) + ")";
  throw OutputError(failure_);
}

RunLog::RunLog(const fs::path& dir)
    : frames_(dir / "frames.csv"), trajectory_(dir / "trajectory.tum"), log_(dir / "log.txt"), dir_(dir) {}

void RunLog::on_start(const std::vector<std::string>& logged_params) {
  std::string header;
  for (const auto& c : frame_log_leading_columns()) header += (header.empty() ? "" : ",") + c;
  for (const auto& c : logged_params) header += "," + csv_field(c);
  for (const auto& c : frame_log_trailing_columns()) header += "," + c;
  frames_.write_line(header);
  header_written_ = true;
}

std::string RunLog::format_row(const FrameRecord& r) {
  std::string row;
  auto add = [&](const std::string& field) { row += (row.empty() ? "" : ",") + field; };
  add(std::to_string(r.t_ns));
  add(std::to_string(r.frame_index));
  add(to_string(r.outcome));
  add(csv_field(r.reason));
  add(tracking_status_name(r.status));
  if (r.has_stats) {
    add(std::to_string(r.stats.features_detected));
    add(std::to_string(r.stats.features_tracked));
    add(std::to_string(r.stats.features_stereo_matched));
    add(std::to_string(r.stats.features_used));
    add(std::to_string(r.stats.window_states));
    add(std::to_string(r.stats.iterations));
    add(std::to_string(r.stats.frontend_ns));
    add(std::to_string(r.stats.backend_ns));
  } else {
    for (int i = 0; i < 8; ++i) add("");
  }
  add(r.frame_cpu_ns >= 0 ? std::to_string(r.frame_cpu_ns) : std::string());
  add(std::to_string(r.kappa_f));
  add(std::to_string(r.kappa_p));
  for (double v : r.param_values) add(number_text(v));
  add(csv_field(r.changes));
  add(r.has_resource ? number_text(r.resource.core_usage_percent) : std::string());
  add(r.has_resource ? number_text(r.resource.process_usage_percent) : std::string());
  add(r.stress_active ? "1" : "0");
  add(r.queue_depth >= 0 ? std::to_string(r.queue_depth) : std::string());
  add(r.pose_latency_ns >= 0 ? std::to_string(r.pose_latency_ns) : std::string());
  add(csv_field(r.diagnostics));
  add(r.restart);
  add(r.pose_first >= 0 ? std::to_string(r.pose_first) : std::string());
  return row;
}

void RunLog::on_frame(const FrameRecord& record) {
  frames_.write_line(format_row(record));
  if (!record.has_calibration) return;
  if (!calibration_) {
    calibration_ = std::make_unique<LineFile>(dir_ / "calibration.csv");
    calibration_cameras_ = record.calibration.camera_count;
    calibration_->write_line(calibration_header(calibration_cameras_));
  }
  // The columns are fixed by the first row; an instance made later reports the same rig.
  FrameRecord r = record;
  r.calibration.camera_count = calibration_cameras_;
  calibration_->write_line(calibration_row(r));
}

std::string RunLog::calibration_header(uint32_t camera_count) {
  std::string header = "t_ns,time_offset_ms,extrinsics_estimated,time_offset_estimated";
  for (uint32_t k = 0; k < camera_count; ++k)
    for (const char* c : {"qx", "qy", "qz", "qw", "x", "y", "z"})
      header += ",cam" + std::to_string(k) + "_" + c;
  return header;
}

std::string RunLog::calibration_row(const FrameRecord& record) {
  const crvios_calibration_estimate& c = record.calibration;
  std::string row = std::to_string(c.t_ns) + "," + number_text(c.time_offset_ns * 1e-6) + "," +
                    ((c.estimated & CRVIOS_CALIBRATION_EXTRINSICS) != 0 ? "1" : "0") + "," +
                    ((c.estimated & CRVIOS_CALIBRATION_TIME_OFFSET) != 0 ? "1" : "0");
  for (uint32_t k = 0; k < c.camera_count && k < CRVIOS_MAX_CAMERAS; ++k) {
    Eigen::Matrix3d R;
    for (int r = 0; r < 3; ++r)
      for (int col = 0; col < 3; ++col) R(r, col) = c.T_i_c[k][4 * r + col];
    const Eigen::Quaterniond q(R);
    for (double v : {q.x(), q.y(), q.z(), q.w(), c.T_i_c[k][3], c.T_i_c[k][7], c.T_i_c[k][11]})
      row += "," + number_text(v);
  }
  return row;
}

void RunLog::on_pose(const crvios_state& state) {
  const Eigen::Vector3d p(state.p_w_i[0], state.p_w_i[1], state.p_w_i[2]);
  Eigen::Quaterniond q(state.q_w_i[3], state.q_w_i[0], state.q_w_i[1], state.q_w_i[2]);
  if (!p.allFinite() || !q.coeffs().allFinite() || q.norm() < 1e-9) {
    on_message("estimator state at t_ns=" + std::to_string(state.t_ns) +
               " has a non-finite pose; not written to trajectory.tum");
    return;
  }
  q.normalize();
  trajectory_.write_line(eval::format_tum_line(state.t_ns, p, q));
}

void RunLog::on_message(const std::string& message) {
  ++messages_;
  log_.write_line(message);
}

void write_file_atomically(const fs::path& path, const std::string& content) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw OutputError(tmp.string() + ": cannot create (" + std::strerror(errno) + ")");
    out << content;
    out.flush();
    if (!out) {
      const std::string why = std::strerror(errno);
      out.close();
      std::error_code ec;
      fs::remove(tmp, ec);  // the previous version of `path` stays as it was
      throw OutputError(tmp.string() + ": write failed (" + why + "); " + path.string() + " left as it was");
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw OutputError(path.string() + ": cannot replace (" + ec.message() + ")");
}

}  // namespace crvios::run
