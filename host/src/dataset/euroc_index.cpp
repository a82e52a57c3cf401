#include "dataset/euroc_index.hpp"

#include "dataset/csv_reader.hpp"

namespace crvios::dataset::detail {

namespace {

// Strictly increasing time is what every consumer assumes; a violation is a
// broken file, reported with both lines involved.
class TimeOrder {
 public:
  void check(const CsvReader& csv, int64_t t_ns) {
    if (previous_line_ > 0 && t_ns == previous_)
      csv.fail("duplicate timestamp " + std::to_string(t_ns) + " (also on line " + std::to_string(previous_line_) + ")");
    if (previous_line_ > 0 && t_ns < previous_)
      csv.fail("timestamp " + std::to_string(t_ns) + " is earlier than " + std::to_string(previous_) + " on line " +
               std::to_string(previous_line_) + "; rows must be sorted by increasing time");
    previous_ = t_ns;
    previous_line_ = csv.line();
  }

 private:
  int64_t previous_ = 0;
  long previous_line_ = 0;
};

std::vector<CameraEntry> read_camera_rows(CsvReader& csv) {
  TimeOrder order;
  std::vector<CameraEntry> out;
  while (csv.next_row()) {
    csv.expect_fields(2, "#timestamp [ns],filename");
    CameraEntry e;
    e.t_ns = csv.timestamp_at(0, "timestamp [ns]");
    order.check(csv, e.t_ns);
    e.filename = std::string(csv.field(1));
    if (e.filename.empty()) csv.fail("column 2 (filename): expected an image file name, found nothing");
    e.line = csv.line();
    out.push_back(std::move(e));
  }
  return out;
}

std::vector<ImuSample> read_imu_rows(CsvReader& csv, std::vector<long>* lines) {
  static const char* const kColumns[7] = {"timestamp [ns]",     "w_RS_S_x [rad s^-1]", "w_RS_S_y [rad s^-1]",
                                          "w_RS_S_z [rad s^-1]", "a_RS_S_x [m s^-2]",   "a_RS_S_y [m s^-2]",
                                          "a_RS_S_z [m s^-2]"};
  TimeOrder order;
  std::vector<ImuSample> out;
  while (csv.next_row()) {
    csv.expect_fields(7, "#timestamp [ns],w_x,w_y,w_z [rad/s],a_x,a_y,a_z [m/s^2]");
    ImuSample s;
    s.t_ns = csv.timestamp_at(0, kColumns[0]);
    order.check(csv, s.t_ns);
    for (int k = 0; k < 3; ++k) {
      s.gyro_i[k] = csv.real_at(static_cast<size_t>(1 + k), kColumns[1 + k]);
      s.accel_i[k] = csv.real_at(static_cast<size_t>(4 + k), kColumns[4 + k]);
    }
    out.push_back(s);
    if (lines != nullptr) lines->push_back(csv.line());
  }
  return out;
}

}  // namespace

std::vector<CameraEntry> read_camera_csv(const std::string& path) {
  CsvReader csv(path);
  return read_camera_rows(csv);
}

std::vector<CameraEntry> read_camera_csv(std::istream& in, const std::string& name) {
  CsvReader csv(in, name);
  return read_camera_rows(csv);
}

std::vector<ImuSample> read_imu_csv(const std::string& path, std::vector<long>* lines) {
  CsvReader csv(path);
  return read_imu_rows(csv, lines);
}

std::vector<ImuSample> read_imu_csv(std::istream& in, const std::string& name, std::vector<long>* lines) {
  CsvReader csv(in, name);
  return read_imu_rows(csv, lines);
}

}  // namespace crvios::dataset::detail
