#include "node/live_source.hpp"

#include "bag/image_convert.hpp"

namespace crvios::ros_node {

namespace {

int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

void LiveSource::add_imu(const sensor_msgs::Imu& msg) {
  run::SensorEvent e;
  e.kind = run::SensorEvent::Kind::Imu;
  e.t_ns = static_cast<int64_t>(msg.header.stamp.toNSec());
  e.imu.struct_size = sizeof e.imu;
  e.imu.t_ns = e.t_ns;
  e.imu.gyro_i[0] = msg.angular_velocity.x;
  e.imu.gyro_i[1] = msg.angular_velocity.y;
  e.imu.gyro_i[2] = msg.angular_velocity.z;
  e.imu.accel_i[0] = msg.linear_acceleration.x;
  e.imu.accel_i[1] = msg.linear_acceleration.y;
  e.imu.accel_i[2] = msg.linear_acceleration.z;
  std::lock_guard<std::mutex> lock(mutex_);
  ++counts_.imu_in;
  if (e.t_ns <= last_imu_ns_ || e.t_ns <= released_until_ns_) {
    ++counts_.imu_late;
    return;
  }
  last_imu_ns_ = e.t_ns;
  imu_waiting_.push_back(std::move(e));
  // Without frames (no camera publishing yet) the samples would pile up:
  // the oldest go, as a dataset stream leaves out samples long before its
  // first frame.
  if (imu_waiting_.size() > kMaxImuWaiting) {
    imu_waiting_.pop_front();
    ++counts_.imu_discarded;
  }
  release_locked();
}

void LiveSource::add_frame(const std::vector<const sensor_msgs::Image*>& images) {
  const int64_t arrival = steady_ns();
  run::SensorEvent e;
  e.kind = run::SensorEvent::Kind::Frame;
  e.t_ns = static_cast<int64_t>(images.front()->header.stamp.toNSec());
  std::string error;
  for (const sensor_msgs::Image* image : images) {
    cv::Mat grey = bag::to_grey(*image, error);
    if (grey.empty()) break;
    e.images.push_back(std::move(grey));
  }
  std::lock_guard<std::mutex> lock(mutex_);
  ++counts_.frames_in;
  if (e.images.size() != images.size()) {
    if (counts_.frames_bad_image++ == 0) first_bad_image_ = "frame " + std::to_string(e.t_ns) + ": image " + error;
    return;
  }
  if (e.t_ns <= released_until_ns_ || frames_waiting_.count(e.t_ns) != 0) {
    ++counts_.frames_late;
    return;
  }
  arrival_ns_[e.t_ns] = arrival;
  frames_waiting_.emplace(e.t_ns, std::move(e));
  release_locked();
}

void LiveSource::release_locked() {
  bool released = false;
  while (!frames_waiting_.empty() && last_imu_ns_ >= frames_waiting_.begin()->first) {
    run::SensorEvent frame = std::move(frames_waiting_.begin()->second);
    frames_waiting_.erase(frames_waiting_.begin());
    while (!imu_waiting_.empty() && imu_waiting_.front().t_ns <= frame.t_ns) {
      out_.push_back(std::move(imu_waiting_.front()));
      imu_waiting_.pop_front();
    }
    frame.frame_index = next_frame_index_++;
    released_until_ns_ = frame.t_ns;
    out_.push_back(std::move(frame));
    released = true;
  }
  if (released) ready_.notify_one();
}

void LiveSource::close() {
  std::lock_guard<std::mutex> lock(mutex_);
  closed_ = true;
  ready_.notify_all();
}

bool LiveSource::next(run::SensorEvent& out) {
  std::unique_lock<std::mutex> lock(mutex_);
  ready_.wait(lock, [this] { return !out_.empty() || closed_; });
  if (out_.empty()) return false;
  out = std::move(out_.front());
  out_.pop_front();
  return true;
}

int64_t LiveSource::take_arrival_ns(int64_t t_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = arrival_ns_.find(t_ns);
  if (it == arrival_ns_.end()) return -1;
  const int64_t arrival = it->second;
  // Older entries belong to frames that produced no pose (dropped, lost).
  arrival_ns_.erase(arrival_ns_.begin(), std::next(it));
  return arrival;
}

LiveSource::Counts LiveSource::counts() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counts_;
}

std::string LiveSource::first_bad_image() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return first_bad_image_;
}

}  // namespace crvios::ros_node
