// Reading EuRoC ASL / TUM trajectory files and writing TUM.
#include "crvios/host/eval/trajectory.hpp"

#include "crvios/host/error.hpp"

#include <algorithm>
#include <cerrno>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace crvios::eval {
namespace {

// Signed 128-bit arithmetic keeps 19+ significant digits of a TUM time exact.
__extension__ typedef __int128 i128;

std::string trim(const std::string& s) {
  const char* ws = " \t\r\n";
  const size_t b = s.find_first_not_of(ws);
  if (b == std::string::npos) return "";
  const size_t e = s.find_last_not_of(ws);
  return s.substr(b, e - b + 1);
}

bool is_data_line(const std::string& trimmed) { return !trimmed.empty() && trimmed[0] != '#'; }

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) fields.push_back(trim(field));
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

std::vector<std::string> split_ws(const std::string& line) {
  std::vector<std::string> fields;
  std::istringstream in(line);
  std::string field;
  while (in >> field) fields.push_back(field);
  return fields;
}

struct LineContext {
  const std::string& path;
  long line;
  [[noreturn]] void fail(const std::string& message) const { throw InputError::at(path, line, message); }
};

double parse_real(const std::string& text, const char* what, const LineContext& ctx) {
  if (text.empty()) ctx.fail(std::string("empty field, expected a number for ") + what);
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0')
    ctx.fail(std::string("expected a number for ") + what + ", found '" + text + "'");
  if (!std::isfinite(v) || errno == ERANGE)
    ctx.fail(std::string("non-finite or out-of-range value for ") + what + ": '" + text + "'");
  return v;
}

int64_t parse_ns_integer(const std::string& text, const LineContext& ctx) {
  if (text.empty()) ctx.fail("empty timestamp, expected integer nanoseconds");
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (end == text.c_str() || *end != '\0')
    ctx.fail("expected an integer timestamp in nanoseconds (EuRoC csv), found '" + text + "'");
  if (errno == ERANGE) ctx.fail("timestamp out of range: '" + text + "'");
  return static_cast<int64_t>(v);
}

// Seconds as decimal text ("1403715529.112143517", "1.403715529112143517e+09")
// to ns, rounded half away from zero, without going through a double.
int64_t parse_seconds_to_ns(const std::string& text, const LineContext& ctx) {
  const auto bad = [&]() { ctx.fail("expected a timestamp in seconds (TUM), found '" + text + "'"); };
  size_t k = 0;
  bool negative = false;
  if (k < text.size() && (text[k] == '+' || text[k] == '-')) negative = text[k++] == '-';
  i128 digits = 0;
  int significant = 0;
  int exponent10 = 0;  // value = digits * 10^exponent10
  bool any_digit = false;
  bool seen_point = false;
  for (; k < text.size(); ++k) {
    const char c = text[k];
    if (c == '.') {
      if (seen_point) bad();
      seen_point = true;
      continue;
    }
    if (c < '0' || c > '9') break;
    any_digit = true;
    if (significant < 30) {
      digits = digits * 10 + (c - '0');
      if (digits != 0) ++significant;
      if (seen_point) --exponent10;
    } else if (!seen_point) {
      ++exponent10;  // dropped digit beyond 30 significant ones
    }
  }
  if (!any_digit) bad();
  if (k < text.size()) {
    if (text[k] != 'e' && text[k] != 'E') bad();
    ++k;
    bool exp_negative = false;
    if (k < text.size() && (text[k] == '+' || text[k] == '-')) exp_negative = text[k++] == '-';
    if (k >= text.size()) bad();
    int e = 0;
    for (; k < text.size(); ++k) {
      if (text[k] < '0' || text[k] > '9') bad();
      e = e * 10 + (text[k] - '0');
      if (e > 400) ctx.fail("timestamp exponent out of range: '" + text + "'");
    }
    exponent10 += exp_negative ? -e : e;
  }
  int shift = exponent10 + 9;  // to nanoseconds
  const i128 limit = static_cast<i128>(std::numeric_limits<int64_t>::max());
  if (shift >= 0) {
    for (; shift > 0 && digits != 0; --shift) {
      digits *= 10;
      if (digits > limit) ctx.fail("timestamp out of range: '" + text + "'");
    }
  } else {
    i128 divisor = 1;
    for (; shift < 0; ++shift) {
      if (divisor > limit) {  // far below 1 ns
        digits = 0;
        divisor = 1;
        break;
      }
      divisor *= 10;
    }
    digits = (digits + divisor / 2) / divisor;
  }
  if (digits > limit) ctx.fail("timestamp out of range: '" + text + "'");
  const int64_t ns = static_cast<int64_t>(digits);
  return negative ? -ns : ns;
}

Eigen::Quaterniond checked_quaternion(double w, double x, double y, double z, const LineContext& ctx,
                                      size_t& normalized) {
  const double norm = std::sqrt(w * w + x * x + y * y + z * z);
  if (norm < 1e-9) ctx.fail("quaternion is zero");
  // Files print 4-6 decimals: small deviations are rounding, large ones an error.
  if (std::abs(norm - 1.0) > 1e-2) {
    std::ostringstream msg;
    msg << "quaternion is not unit (norm " << norm << ", expected 1 within 0.01)";
    ctx.fail(msg.str());
  }
  if (std::abs(norm - 1.0) > 1e-6) ++normalized;
  return Eigen::Quaterniond(w / norm, x / norm, y / norm, z / norm);
}

std::ifstream open_input(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError::at(path, 0, std::string("cannot open trajectory file: ") + std::strerror(errno));
  return in;
}

TrajectoryFormat detect_format(std::istream& in, const std::string& path) {
  std::string line;
  while (std::getline(in, line)) {
    const std::string t = trim(line);
    if (!is_data_line(t)) continue;
    return t.find(',') != std::string::npos ? TrajectoryFormat::EurocCsv : TrajectoryFormat::Tum;
  }
  throw InputError::at(path, 0, "no pose in trajectory file (only comments or empty lines)");
}

Trajectory read_poses(std::istream& in, const std::string& path, TrajectoryFormat format, const ReadOptions& options,
                      ReadReport* report) {
  ReadReport local;
  ReadReport& rep = report ? *report : local;
  rep = ReadReport{};
  rep.format = format;
  Trajectory out;
  std::string line;
  long line_no = 0;
  long previous_line = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = trim(line);
    if (!is_data_line(t)) continue;
    const LineContext ctx{path, line_no};
    StampedPose pose;
    if (format == TrajectoryFormat::EurocCsv) {
      const auto f = split_csv(t);
      if (f.size() < 8)
        ctx.fail("expected at least 8 comma-separated fields (timestamp [ns], p x y z, q w x y z), found " +
                 std::to_string(f.size()));
      pose.t_ns = parse_ns_integer(f[0], ctx);
      pose.p = {parse_real(f[1], "p_x", ctx), parse_real(f[2], "p_y", ctx), parse_real(f[3], "p_z", ctx)};
      pose.q = checked_quaternion(parse_real(f[4], "q_w", ctx), parse_real(f[5], "q_x", ctx),
                                  parse_real(f[6], "q_y", ctx), parse_real(f[7], "q_z", ctx), ctx, rep.normalized);
    } else {
      const auto f = split_ws(t);
      if (f.size() != 8)
        ctx.fail("expected 8 space-separated fields (timestamp [s] x y z qx qy qz qw), found " +
                 std::to_string(f.size()));
      pose.t_ns = parse_seconds_to_ns(f[0], ctx);
      pose.p = {parse_real(f[1], "x", ctx), parse_real(f[2], "y", ctx), parse_real(f[3], "z", ctx)};
      pose.q = checked_quaternion(parse_real(f[7], "qw", ctx), parse_real(f[4], "qx", ctx),
                                  parse_real(f[5], "qy", ctx), parse_real(f[6], "qz", ctx), ctx, rep.normalized);
    }
    if (!out.empty() && pose.t_ns == out.back().t_ns && options.allow_equal_times) {
      if (rep.equal_times++ == 0) rep.first_equal_line = line_no;
    } else if (!out.empty() && pose.t_ns <= out.back().t_ns) {
      ctx.fail("timestamp " + format_tum_time(pose.t_ns) + " s is not after the previous one (" +
               format_tum_time(out.back().t_ns) + " s, line " + std::to_string(previous_line) +
               (pose.t_ns == out.back().t_ns ? "); times must increase strictly"
                                             : "); times must increase"));
    }
    previous_line = line_no;
    out.push_back(pose);
  }
  if (in.bad()) throw InputError::at(path, line_no, "read error");
  if (out.empty()) throw InputError::at(path, 0, "no pose in trajectory file");
  return out;
}

}  // namespace

TrajectoryFormat detect_trajectory_format(const std::string& path) {
  std::ifstream in = open_input(path);
  return detect_format(in, path);
}

Trajectory read_trajectory(const std::string& path, const ReadOptions& options, ReadReport* report) {
  return read_trajectory(path, detect_trajectory_format(path), options, report);
}

Trajectory read_trajectory(const std::string& path, TrajectoryFormat format, const ReadOptions& options,
                           ReadReport* report) {
  std::ifstream in = open_input(path);
  return read_poses(in, path, format, options, report);
}

Trajectory read_trajectory_text(const std::string& text, const std::string& name, const ReadOptions& options,
                                ReadReport* report) {
  std::istringstream detect(text);
  const TrajectoryFormat format = detect_format(detect, name);
  std::istringstream in(text);
  return read_poses(in, name, format, options, report);
}

std::string format_tum_time(int64_t t_ns) {
  // Unsigned magnitude so that INT64_MIN does not overflow.
  const bool negative = t_ns < 0;
  const uint64_t mag = negative ? static_cast<uint64_t>(-(t_ns + 1)) + 1u : static_cast<uint64_t>(t_ns);
  char buf[48];
  std::snprintf(buf, sizeof buf, "%s%" PRIu64 ".%09" PRIu64, negative ? "-" : "", mag / 1000000000u,
                mag % 1000000000u);
  return buf;
}

TumWriter::TumWriter(const std::string& path, bool header) : path_(path) {
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) throw InputError::at(path, 0, std::string("cannot create trajectory file: ") + std::strerror(errno));
  if (header) {
    std::fputs("# timestamp tx ty tz qx qy qz qw\n", file_);
    std::fflush(file_);
  }
}

TumWriter::~TumWriter() {
  if (file_) std::fclose(file_);
}

void TumWriter::write(const StampedPose& pose) { write(pose.t_ns, pose.p, pose.q); }

std::string format_tum_line(int64_t t_ns, const Eigen::Vector3d& p_w_b, const Eigen::Quaterniond& q_w_b) {
  // %.9f of a diverged estimate (1e300 m) is 300 digits: size it, do not truncate.
  const std::string t = format_tum_time(t_ns);
  const auto print = [&](char* buffer, size_t size) {
    return std::snprintf(buffer, size, "%s %.9f %.9f %.9f %.9f %.9f %.9f %.9f", t.c_str(), p_w_b.x(), p_w_b.y(),
                         p_w_b.z(), q_w_b.x(), q_w_b.y(), q_w_b.z(), q_w_b.w());
  };
  std::string line(static_cast<size_t>(std::max(print(nullptr, 0), 0)) + 1, '\0');
  print(line.data(), line.size());
  line.pop_back();
  return line;
}

void TumWriter::write(int64_t t_ns, const Eigen::Vector3d& p_w_b, const Eigen::Quaterniond& q_w_b) {
  const std::string line = format_tum_line(t_ns, p_w_b, q_w_b) + "\n";
  if (std::fputs(line.c_str(), file_) < 0 || std::fflush(file_) != 0)
    throw std::runtime_error(path_ + ": cannot write trajectory: " + std::strerror(errno));
  ++count_;
}

void write_tum(const std::string& path, const Trajectory& trajectory) {
  TumWriter writer(path, true);
  for (const auto& pose : trajectory) writer.write(pose);
}

}  // namespace crvios::eval
