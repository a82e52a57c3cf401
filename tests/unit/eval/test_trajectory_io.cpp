#include <doctest/doctest.h>

#include "crvios/host/error.hpp"
#include "crvios/host/eval/trajectory.hpp"
#include "synthetic.hpp"

#include <filesystem>
#include <fstream>

using namespace crvios::eval;
using crvios::eval::testing::tmp_path;

namespace {

std::string write_file(const std::string& name, const std::string& content) {
  std::filesystem::create_directories(CRVIOS_TEST_TMP_DIR);
  const std::string path = tmp_path(name);
  std::ofstream(path) << content;
  return path;
}

// The InputError message for reading `content`, or "" if it was accepted.
std::string error_of(const std::string& name, const std::string& content, const ReadOptions& options = {}) {
  const std::string path = write_file(name, content);
  try {
    read_trajectory(path, options);
  } catch (const crvios::InputError& e) {
    return e.what();
  }
  return "";
}

const char* kEurocHeader =
    "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z []\n";

}  // namespace

TEST_CASE("TUM seconds are converted to nanoseconds exactly") {
  const std::string path = write_file("sci.tum",
                                      "# timestamp tx ty tz qx qy qz qw\n"
                                      "1.403715529112143517e+09 1 2 3 0 0 0 1\n"
                                      "1403715529.212143 1 2 3 0 0 0 1\n"
                                      "1403715529.3121435 1 2 3 0 0 0 1\n"
                                      "14037155294.12143e-1 1 2 3 0 0 0 1\n");
  const Trajectory t = read_trajectory(path);
  REQUIRE(t.size() == 4);
  CHECK(t[0].t_ns == 1403715529112143517LL);
  CHECK(t[1].t_ns == 1403715529212143000LL);
  CHECK(t[2].t_ns == 1403715529312143500LL);
  CHECK(t[3].t_ns == 1403715529412143000LL);
  CHECK(detect_trajectory_format(path) == TrajectoryFormat::Tum);
}

TEST_CASE("EuRoC csv: ns timestamps, quaternion w x y z, extra columns ignored") {
  const std::string path = write_file("gt.csv", std::string(kEurocHeader) +
                                                    "1403715524907143168,0.5,1.9,0.97,0,1,0,0,0.1,0.2,0.3\n"
                                                    "1403715524912143104, 0.6 ,2.0,0.98,0.7071068,0,0,0.7071068\n");
  REQUIRE(detect_trajectory_format(path) == TrajectoryFormat::EurocCsv);
  const Trajectory t = read_trajectory(path);
  REQUIRE(t.size() == 2);
  CHECK(t[0].t_ns == 1403715524907143168LL);
  CHECK(t[0].p.x() == doctest::Approx(0.5));
  CHECK(t[0].q.x() == doctest::Approx(1.0));
  CHECK(t[0].q.w() == doctest::Approx(0.0));
  CHECK(t[1].p.x() == doctest::Approx(0.6));
  CHECK(t[1].q.z() == doctest::Approx(std::sqrt(0.5)));
}

TEST_CASE("TumWriter round trip keeps ns times and poses, flushing each line") {
  const Trajectory in = crvios::eval::testing::lissajous(20);
  const std::string path = tmp_path("roundtrip.tum");
  std::filesystem::create_directories(CRVIOS_TEST_TMP_DIR);
  {
    TumWriter w(path);
    for (size_t k = 0; k < in.size(); ++k) {
      StampedPose p = in[k];
      p.t_ns += static_cast<int64_t>(k) * 7;  // odd ns digits
      w.write(p);
      if (k == 0) {
        // Flushed: readable while the writer is still open.
        CHECK(read_trajectory(path).size() == 1);
      }
    }
    CHECK(w.count() == in.size());
  }
  const Trajectory out = read_trajectory(path);
  REQUIRE(out.size() == in.size());
  for (size_t k = 0; k < in.size(); ++k) {
    CHECK(out[k].t_ns == in[k].t_ns + static_cast<int64_t>(k) * 7);
    CHECK((out[k].p - in[k].p).norm() < 1e-8);
    CHECK(out[k].q.angularDistance(in[k].q) < 1e-8);
  }
}

TEST_CASE("format_tum_time prints full ns precision") {
  CHECK(format_tum_time(1403715529112143517LL) == "1403715529.112143517");
  CHECK(format_tum_time(5) == "0.000000005");
  CHECK(format_tum_time(-1500000000LL) == "-1.500000000");
}

TEST_CASE("bad lines are refused with file:line") {
  const std::string ok = "1.0 0 0 0 0 0 0 1\n";
  std::string e = error_of("badnum.tum", ok + "2.0 0 abc 0 0 0 0 1\n");
  CHECK(e.find("eval_badnum.tum:2:") != std::string::npos);
  CHECK(e.find("'abc'") != std::string::npos);

  e = error_of("count.tum", "# c\n" + ok + "2.0 0 0 0 0 0 1\n");
  CHECK(e.find("eval_count.tum:3:") != std::string::npos);
  CHECK(e.find("found 7") != std::string::npos);

  e = error_of("order.tum", ok + "0.5 0 0 0 0 0 0 1\n");
  CHECK(e.find("eval_order.tum:2:") != std::string::npos);
  CHECK(e.find("not after") != std::string::npos);

  e = error_of("equal.tum", ok + ok);
  CHECK(e.find("eval_equal.tum:2:") != std::string::npos);
  ReadOptions allow;
  allow.allow_equal_times = true;
  CHECK(error_of("equal2.tum", ok + ok, allow).empty());
  CHECK(error_of("order2.tum", ok + "0.5 0 0 0 0 0 0 1\n", allow).find("eval_order2.tum:2:") != std::string::npos);

  e = error_of("zeroq.tum", ok + "2.0 0 0 0 0 0 0 0\n");
  CHECK(e.find("eval_zeroq.tum:2:") != std::string::npos);
  CHECK(e.find("zero") != std::string::npos);

  e = error_of("bigq.tum", ok + "2.0 0 0 0 0 0 0 1.5\n");
  CHECK(e.find("eval_bigq.tum:2:") != std::string::npos);
  CHECK(e.find("not unit") != std::string::npos);

  e = error_of("nan.tum", ok + "2.0 nan 0 0 0 0 0 1\n");
  CHECK(e.find("eval_nan.tum:2:") != std::string::npos);

  e = error_of("badtime.csv", std::string(kEurocHeader) + "1403715524907143168,0,0,0,1,0,0,0\n1.5e9,0,0,0,1,0,0,0\n");
  CHECK(e.find("eval_badtime.csv:3:") != std::string::npos);
  CHECK(e.find("nanoseconds") != std::string::npos);

  e = error_of("short.csv", std::string(kEurocHeader) + "1403715524907143168,0,0,0,1,0,0\n");
  CHECK(e.find("eval_short.csv:2:") != std::string::npos);

  CHECK(error_of("empty.tum", "# only a comment\n\n").find("no pose") != std::string::npos);
  CHECK_THROWS_AS(read_trajectory(tmp_path("does_not_exist.tum")), crvios::InputError);
}

TEST_CASE("slightly non-unit quaternions are normalized and counted") {
  const std::string path = write_file("norm.tum", "1.0 0 0 0 0 0 0 1.001\n2.0 0 0 0 0 0 0 1\n");
  ReadReport report;
  const Trajectory t = read_trajectory(path, ReadOptions{}, &report);
  CHECK(t[0].q.norm() == doctest::Approx(1.0).epsilon(1e-12));
  CHECK(report.normalized == 1);
}
