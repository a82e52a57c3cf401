// The CSV indexes of a EuRoC folder: cam<k>/data.csv and imu0/data.csv.
#pragma once

#include "crvios/host/dataset/euroc.hpp"

#include <cstdint>
#include <istream>
#include <string>
#include <vector>

namespace crvios::dataset::detail {

struct CameraEntry {
  int64_t t_ns = 0;
  std::string filename;  ///< relative to cam<k>/data/
  long line = 0;         ///< line in data.csv, for messages
};

/// Rows "t_ns,filename", strictly increasing in time. Throws InputError.
std::vector<CameraEntry> read_camera_csv(const std::string& path);

/// Rows "t_ns,wx,wy,wz,ax,ay,az", strictly increasing in time, all finite.
/// Throws InputError. `lines`, when given, gets each sample's line in the file.
std::vector<ImuSample> read_imu_csv(const std::string& path, std::vector<long>* lines = nullptr);

/// The same from a stream (the fuzz harnesses); `name` stands for the file.
std::vector<CameraEntry> read_camera_csv(std::istream& in, const std::string& name);
std::vector<ImuSample> read_imu_csv(std::istream& in, const std::string& name, std::vector<long>* lines = nullptr);

}  // namespace crvios::dataset::detail
