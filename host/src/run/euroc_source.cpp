#include "run/euroc_source.hpp"

namespace crvios::run::detail {

bool EurocSource::next(SensorEvent& out) {
  for (;;) {
    if (!dataset_.next(event_, /*load_images=*/false)) return false;
    if (!range_) break;
    const int64_t t = event_.kind == dataset::Event::Kind::Imu ? event_.imu.t_ns : event_.frame.t_ns;
    if (t > range_->end_ns) return false;
    if (t >= range_->begin_ns) break;
  }
  if (event_.kind == dataset::Event::Kind::Imu) {
    out.kind = SensorEvent::Kind::Imu;
    out.t_ns = event_.imu.t_ns;
    out.imu = crvios_imu_sample{};
    out.imu.struct_size = sizeof out.imu;
    out.imu.t_ns = event_.imu.t_ns;
    for (int k = 0; k < 3; ++k) {
      out.imu.gyro_i[k] = event_.imu.gyro_i[k];
      out.imu.accel_i[k] = event_.imu.accel_i[k];
    }
    out.images.clear();
    out.images_deferred = false;
  } else {
    out.kind = SensorEvent::Kind::Frame;
    out.t_ns = event_.frame.t_ns;
    out.frame_index = event_.frame.index;
    out.images.clear();
    out.images_deferred = true;
  }
  return true;
}

bool EurocSource::load_images(SensorEvent& event, std::string& error) {
  // Its own Frame (not event_, which the reader thread reuses).
  dataset::Frame frame;
  frame.index = static_cast<size_t>(event.frame_index);
  if (!dataset_.load_images(frame, &error)) return false;
  event.images = std::move(frame.images);
  event.images_deferred = false;
  return true;
}

}  // namespace crvios::run::detail
