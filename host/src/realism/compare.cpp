#include "crvios/host/realism/compare.hpp"

#include "crvios/host/error.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace crvios::realism {

namespace fs = std::filesystem;

namespace {

dataset::OpenOptions open_options(const std::string& root) {
  fs::path base(root);
  if (fs::is_directory(base / "mav0")) base /= "mav0";
  dataset::OpenOptions o;
  o.cameras = fs::exists(base / "cam1" / "data.csv") ? 2 : 1;
  o.imu_lead_s = -1;
  o.trim_imu_after_last_frame = false;
  return o;
}

bool wanted(int64_t t, const std::vector<int64_t>& sorted, int64_t tolerance) {
  if (sorted.empty()) return true;
  const auto it = std::lower_bound(sorted.begin(), sorted.end(), t - tolerance);
  return it != sorted.end() && *it <= t + tolerance;
}

std::optional<std::string> own_groundtruth(const dataset::EurocDataset& d, const std::string& root) {
  if (auto p = d.groundtruth_path()) return p;
  for (const fs::path& p : {fs::path(root) / "groundtruth.tum", fs::path(root) / "groundtruth.csv"})
    if (fs::exists(p)) return p.string();
  return std::nullopt;
}

double mean_of(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? std::nan("") : s / static_cast<double>(v.size());
}

nlohmann::json to_json(const ClipStats& s) {
  nlohmann::json j{{"frames", s.frames},         {"fast_corners", s.fast_corners}, {"grid_coverage", s.grid_coverage},
                   {"intensity_mean", s.mean},   {"intensity_std", s.std_dev},     {"noise_sigma", s.noise},
                   {"laplacian_var", s.sharpness}, {"gradient_energy", s.gradient}, {"klt_survival", s.klt_survival}};
  if (s.stereo_match) j["stereo_match"] = *s.stereo_match;
  j["fast_band_share"] = s.fast_band_share;
  if (!s.stereo_band_share.empty()) {
    j["stereo_band_share"] = s.stereo_band_share;
    j["stereo_band_match"] = s.stereo_band_match;
  }
  if (s.imu) {
    auto axes = [](const std::vector<Eigen::Vector3d>& v) {
      nlohmann::json a = nlohmann::json::array();
      for (const auto& x : v) a.push_back({x.x(), x.y(), x.z()});
      return a;
    };
    j["imu"] = {{"bands_hz", s.imu->bands}, {"gyro", s.imu->gyro},         {"accel", s.imu->accel},
                {"samples", s.imu->samples}, {"segment", s.imu->segment},  {"fine_bands_hz", s.imu->fine},
                {"gyro_psd", axes(s.imu->gyro_psd)}, {"accel_psd", axes(s.imu->accel_psd)}};
  }
  return j;
}

}  // namespace

std::vector<int64_t> clip_times(const std::string& root) {
  return dataset::EurocDataset::open(root, open_options(root)).frame_times_ns();
}

Clip load_clip(const std::string& root, const std::vector<int64_t>& only_ns, int64_t tolerance_ns) {
  dataset::EurocDataset d = dataset::EurocDataset::open(root, open_options(root));
  Clip c;
  c.root = root;
  c.calibration = d.calibration();
  c.groundtruth = own_groundtruth(d, root);
  std::vector<int64_t> sorted = only_ns;
  std::sort(sorted.begin(), sorted.end());
  dataset::Event e;
  while (d.next(e, false)) {
    if (e.kind == dataset::Event::Kind::Imu) {
      c.imu.push_back(e.imu);
      continue;
    }
    if (!wanted(e.frame.t_ns, sorted, tolerance_ns) || !d.load_images(e.frame)) continue;
    c.t_ns.push_back(e.frame.t_ns);
    c.cam0.push_back(e.frame.images[0]);
    if (e.frame.images.size() > 1) c.cam1.push_back(e.frame.images[1]);
  }
  return c;
}

namespace {

StereoGeometry stereo_geometry(const Calibration& c) {
  auto K = [](const CameraCalibration& cam) { return cv::Matx33d(cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1); };
  StereoGeometry g;
  g.K0 = K(c.cameras[0]);
  g.K1 = K(c.cameras[1]);
  g.D0 = c.cameras[0].distortion_coefficients;
  g.D1 = c.cameras[1].distortion_coefficients;
  const Eigen::Isometry3d T_c1_c0 = c.cameras[1].T_b_c.inverse() * c.cameras[0].T_b_c;
  const Eigen::Vector3d t = T_c1_c0.translation();
  Eigen::Matrix3d tx;
  tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  const Eigen::Matrix3d E = tx * T_c1_c0.linear();
  for (int r = 0; r < 3; ++r)
    for (int col = 0; col < 3; ++col) g.E(r, col) = E(r, col);
  return g;
}

}  // namespace

ClipStats measure_clip(const Clip& clip, const StatOptions& o) {
  ClipStats s;
  std::optional<StereoGeometry> geometry;
  if (!clip.cam1.empty() && clip.calibration.cameras.size() > 1 &&
      clip.calibration.cameras[0].distortion == Distortion::Radtan &&
      clip.calibration.cameras[1].distortion == Distortion::Radtan)
    geometry = stereo_geometry(clip.calibration);
  s.frames = clip.cam0.size();
  std::vector<double> corners, cover, mean, sd, noise, sharp, grad, stereo;
  std::vector<double> fast_bands(kRowBands, 0.0);
  BandCounts stereo_bands;
  for (size_t k = 0; k < clip.cam0.size(); ++k) {
    const cv::Mat& img = clip.cam0[k];
    const std::vector<cv::Point2f> pts = fast_corners(img, o);
    for (const auto& p : pts) fast_bands[static_cast<size_t>(row_band(p.y, img.rows))] += 1;
    corners.push_back(static_cast<double>(pts.size()));
    cover.push_back(grid_coverage(pts, img.size(), o));
    double m = 0, d = 0;
    intensity_mean_std(img, m, d);
    mean.push_back(m);
    sd.push_back(d);
    noise.push_back(noise_sigma(img));
    sharp.push_back(laplacian_variance(img));
    grad.push_back(gradient_energy(img));
    if (k < clip.cam1.size()) {
      const BandCounts b = stereo_match_bands(img, clip.cam1[k], o, geometry ? &*geometry : nullptr);
      double corners_in_pair = 0, matched_in_pair = 0;
      for (int band = 0; band < kRowBands; ++band) {
        corners_in_pair += b.counts[band], matched_in_pair += b.matched[band];
        stereo_bands.counts[band] += b.counts[band];
        stereo_bands.matched[band] += b.matched[band];
      }
      if (corners_in_pair > 0) stereo.push_back(matched_in_pair / corners_in_pair);
    }
  }
  double fast_total = 0, stereo_total = 0;
  for (int band = 0; band < kRowBands; ++band) fast_total += fast_bands[static_cast<size_t>(band)], stereo_total += stereo_bands.counts[band];
  for (double& v : fast_bands) v = fast_total > 0 ? v / fast_total : std::nan("");
  s.fast_band_share = fast_bands;
  if (stereo_total > 0)
    for (int band = 0; band < kRowBands; ++band) {
      s.stereo_band_share.push_back(stereo_bands.counts[band] / stereo_total);
      s.stereo_band_match.push_back(stereo_bands.counts[band] > 0 ? stereo_bands.matched[band] / stereo_bands.counts[band]
                                                                  : std::nan(""));
    }
  s.fast_corners = mean_of(corners);
  s.grid_coverage = mean_of(cover);
  s.mean = mean_of(mean);
  s.std_dev = mean_of(sd);
  s.noise = mean_of(noise);
  s.sharpness = mean_of(sharp);
  s.gradient = mean_of(grad);
  s.klt_survival = klt_survival(clip.cam0, {1, 5, 10}, 5, o);
  if (!stereo.empty()) s.stereo_match = mean_of(stereo);
  if (clip.groundtruth) s.imu = imu_residual_bands(clip.imu, clip.calibration.imu, *clip.groundtruth);
  return s;
}

CompareResult compare(const CompareOptions& options) {
  const std::vector<int64_t> sim_times = clip_times(options.sim_dir);
  Clip real = load_clip(options.real_dir, sim_times, options.match_tolerance_ns);
  if (!options.real_groundtruth.empty()) real.groundtruth = options.real_groundtruth;
  if (real.t_ns.empty())
    throw InputError("sim-compare: no frame of " + options.real_dir + " has a timestamp within " +
                     std::to_string(options.match_tolerance_ns / 1000000.0) + " ms of a frame of " + options.sim_dir +
                     " (render the sim with --frames-from " + options.real_dir + ")");
  Clip sim = load_clip(options.sim_dir, real.t_ns, options.match_tolerance_ns);
  // Stereo only where both are stereo; like with like.
  if (real.cam1.empty() || sim.cam1.empty()) real.cam1.clear(), sim.cam1.clear();
  CompareResult r;
  r.common_frames = std::min(real.t_ns.size(), sim.t_ns.size());
  r.real = measure_clip(real, options.stats);
  r.sim = measure_clip(sim, options.stats);

  if (!options.out_dir.empty()) {
    fs::create_directories(options.out_dir);
    const size_t mid = r.common_frames / 2;
    cv::Mat side;
    cv::hconcat(real.cam0[mid], sim.cam0[std::min(mid, sim.cam0.size() - 1)], side);
    cv::putText(side, "real", {10, 30}, cv::FONT_HERSHEY_SIMPLEX, 1.0, cv::Scalar(255), 2);
    cv::putText(side, "sim", {real.cam0[mid].cols + 10, 30}, cv::FONT_HERSHEY_SIMPLEX, 1.0, cv::Scalar(255), 2);
    const fs::path png = fs::path(options.out_dir) / "side_by_side.png";
    if (!cv::imwrite(png.string(), side)) throw InputError(png.string() + ": cannot write");
    nlohmann::json j{{"real", to_json(r.real)}, {"sim", to_json(r.sim)}, {"real_dir", options.real_dir},
                     {"sim_dir", options.sim_dir}, {"common_frames", r.common_frames},
                     {"side_by_side_t_ns", real.t_ns[mid]}};
    std::ofstream(fs::path(options.out_dir) / "report.json") << j.dump(2) << "\n";
  }
  return r;
}

void print_table(std::ostream& os, const CompareResult& r) {
  char line[160];
  auto row = [&](const char* name, double real, double sim, double bound_ratio, bool multiplicative) {
    const double ratio = sim / real;
    const bool ok = multiplicative ? (ratio <= bound_ratio && ratio >= 1.0 / bound_ratio)
                                   : std::abs(ratio - 1.0) <= bound_ratio;
    std::snprintf(line, sizeof line, "%-28s %12.4g %12.4g %8.3f  %s\n", name, real, sim, ratio, ok ? "ok" : "OUT");
    os << line;
  };
  std::snprintf(line, sizeof line, "%-28s %12s %12s %8s  (images: +-25%%, IMU bands: x1.5)\n", "statistic", "real", "sim",
                "sim/real");
  os << line << "frames compared: " << r.common_frames << "\n";
  row("FAST corners / frame", r.real.fast_corners, r.sim.fast_corners, 0.25, false);
  row("grid cells with a corner", r.real.grid_coverage, r.sim.grid_coverage, 0.25, false);
  auto lower_half = [](const std::vector<double>& share) {
    double v = 0;
    for (size_t b = share.size() / 2; b < share.size(); ++b) v += share[b];
    return v;
  };
  row("FAST corners in lower half", lower_half(r.real.fast_band_share), lower_half(r.sim.fast_band_share), 0.25, false);
  const char* klt[3] = {"KLT survival 1 frame", "KLT survival 5 frames", "KLT survival 10 frames"};
  for (size_t h = 0; h < 3 && h < r.real.klt_survival.size(); ++h) row(klt[h], r.real.klt_survival[h], r.sim.klt_survival[h], 0.25, false);
  if (r.real.stereo_match && r.sim.stereo_match) row("stereo match rate", *r.real.stereo_match, *r.sim.stereo_match, 0.25, false);
  if (!r.real.stereo_band_share.empty() && !r.sim.stereo_band_share.empty()) {
    // Where the stereo matches fail (not a bound: it says why the rate differs).
    for (size_t b = 0; b < r.real.stereo_band_share.size(); ++b) {
      const int rows0 = static_cast<int>(b) * 100 / kRowBands, rows1 = static_cast<int>(b + 1) * 100 / kRowBands;
      std::snprintf(line, sizeof line, "  rows %2d-%3d %%: corners %5.3f / %5.3f, matched %5.3f / %5.3f (real / sim)\n", rows0,
                    rows1, r.real.stereo_band_share[b], r.sim.stereo_band_share[b], r.real.stereo_band_match[b],
                    r.sim.stereo_band_match[b]);
      os << line;
    }
    // Without the bottom band, where a camera on a MAV at rest may see what it
    // stands on (V1_01_micro's cam1 does).
    auto upper = [](const ClipStats& c) {
      double share = 0, matched = 0;
      for (size_t b = 0; b + 1 < c.stereo_band_share.size(); ++b)
        share += c.stereo_band_share[b], matched += c.stereo_band_share[b] * c.stereo_band_match[b];
      return share > 0 ? matched / share : std::nan("");
    };
    std::snprintf(line, sizeof line, "%-28s %12.4g %12.4g %8.3f  (diagnostic, no bound)\n", "  stereo match, rows 0-75 %",
                  upper(r.real), upper(r.sim), upper(r.sim) / upper(r.real));
    os << line;
  }
  row("intensity mean", r.real.mean, r.sim.mean, 0.25, false);
  row("intensity std", r.real.std_dev, r.sim.std_dev, 0.25, false);
  row("noise sigma (DN)", r.real.noise, r.sim.noise, 0.25, false);
  row("Laplacian variance", r.real.sharpness, r.sim.sharpness, 0.25, false);
  row("gradient energy", r.real.gradient, r.sim.gradient, 0.25, false);
  if (r.real.imu && r.sim.imu) {
    for (size_t b = 0; b < r.real.imu->bands.size(); ++b) {
      char name[64];
      std::snprintf(name, sizeof name, "gyro %g-%g Hz (rad/s)^2", r.real.imu->bands[b].first,
                    std::round(r.real.imu->bands[b].second));
      row(name, r.real.imu->gyro[b], r.sim.imu->gyro[b], 1.5, true);
    }
    for (size_t b = 0; b < r.real.imu->bands.size(); ++b) {
      char name[64];
      std::snprintf(name, sizeof name, "accel %g-%g Hz (m/s2)^2", r.real.imu->bands[b].first,
                    std::round(r.real.imu->bands[b].second));
      row(name, r.real.imu->accel[b], r.sim.imu->accel[b], 1.5, true);
    }
  } else {
    os << "IMU bands: not compared (" << (r.real.imu ? "the sim" : "the real folder")
       << " has no ground truth; --real-groundtruth FILE)\n";
  }
}

}  // namespace crvios::realism
