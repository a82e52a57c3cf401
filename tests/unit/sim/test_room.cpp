// The realistic room: the floor's texture apart from the walls', and the
// stand the rig rests on before take-off.
#include <doctest/doctest.h>

#include "crvios/host/sim/scene.hpp"
#include "crvios/host/sim/simulator.hpp"
#include "crvios/host/sim/texture.hpp"

#include <opencv2/features2d.hpp>

#include <cmath>
#include <vector>

using namespace crvios::sim;

namespace {

/// FAST corners (threshold 20, as sim-compare) on a 4 x 4 m texture seen at
/// about one texel per pixel.
size_t corners_of(const SparseTextureOptions& o, uint64_t seed) {
  const cv::Mat texture = paint_sparse_room_texture(1024, 1024, 0.004, seed, o);
  std::vector<cv::KeyPoint> corners;
  cv::FAST(texture, corners, 20, true);
  return corners.size();
}

}  // namespace

TEST_CASE("the realistic floor carries more than twice the corners of the walls") {
  const RoomTextureOptions room;
  size_t floor = 0, walls = 0;
  for (uint64_t seed = 1; seed <= 4; ++seed) floor += corners_of(room.floor, seed), walls += corners_of(room.walls, seed);
  MESSAGE("FAST corners on 4 x (4 x 4 m): floor " << floor << ", walls " << walls);
  CHECK(floor > 2 * walls);  // 2.8 x when written
  CHECK(walls > 0);
}

TEST_CASE("the stand is under the rig at rest, reaches just ahead of it on cam1's side, and is left out where it cannot be") {
  const Eigen::AlignedBox3d room(Eigen::Vector3d(-4, -4, 0), Eigen::Vector3d(4, 4, 4));
  const Eigen::Vector3d p0(1.0, 2.0, 0.95);
  const StandGeometry g;
  // Take-off: straight up, then away.
  std::vector<Eigen::Vector3d> path{p0, p0 + Eigen::Vector3d(0, 0, 0.5), p0 + Eigen::Vector3d(1, 0, 0.5)};

  SUBCASE("heading mostly along +y: the front edge ahead in y, the box to the right (+x)") {
    const auto stand = start_stand(room, path, p0, Eigen::Vector3d(0.3, 0.9, 0), g);
    REQUIRE(stand.has_value());
    CHECK(stand->max().y() == doctest::Approx(p0.y() + g.front_m));
    CHECK(stand->min().y() == doctest::Approx(p0.y() - g.back_m));
    CHECK(stand->min().x() == doctest::Approx(p0.x() - g.left_m));
    CHECK(stand->max().x() == doctest::Approx(p0.x() + g.right_m));
    CHECK(stand->min().z() == doctest::Approx(0.0));
    CHECK(stand->max().z() == doctest::Approx(p0.z() - g.below_m));
  }
  SUBCASE("heading along -x: the front edge ahead in -x, the box to the right (+y)") {
    const auto stand = start_stand(room, path, p0, Eigen::Vector3d(-1, 0.1, 0), g);
    REQUIRE(stand.has_value());
    CHECK(stand->min().x() == doctest::Approx(p0.x() - g.front_m));
    CHECK(stand->max().x() == doctest::Approx(p0.x() + g.back_m));
    CHECK(stand->min().y() == doctest::Approx(p0.y() - g.left_m));
    CHECK(stand->max().y() == doctest::Approx(p0.y() + g.right_m));
  }
  SUBCASE("a rig 20 cm above the floor stands on the floor itself") {
    const Eigen::Vector3d low(1.0, 2.0, 0.2);
    CHECK_FALSE(start_stand(room, {low}, low, Eigen::Vector3d(1, 0, 0), g).has_value());
  }
  SUBCASE("a path that later passes through the stand's place") {
    path.push_back(p0 + Eigen::Vector3d(0, -0.1, -0.3));
    CHECK_FALSE(start_stand(room, path, p0, Eigen::Vector3d(1, 0, 0), g).has_value());
  }
}

TEST_CASE("a sequence that starts at rest gets the stand as its last object; a clean one has none") {
  SimOptions o;
  o.out_dir = "unused";  // prepare_simulation writes nothing
  o.duration_s = 6;
  o.stationary_s = 2;
  const SimSetup clean = prepare_simulation(o);
  o.stand = StandGeometry{};
  const SimSetup realistic = prepare_simulation(o);
  CHECK_FALSE(clean.stand.has_value());
  REQUIRE(realistic.stand.has_value());
  REQUIRE(realistic.scene->objects().size() >= 1);
  CHECK(realistic.stand->isApprox(realistic.scene->objects().back()));
  const Eigen::AlignedBox3d& stand = realistic.scene->objects().back();
  const Eigen::Vector3d p0 = realistic.trajectory.position(realistic.time_of(realistic.imu_times_ns.front()));
  CHECK(stand.max().z() == doctest::Approx(p0.z() - o.stand->below_m));
  CHECK(stand.min().z() == doctest::Approx(realistic.scene->room().min().z()));
  CHECK(stand.contains(Eigen::Vector3d(p0.x(), p0.y(), stand.max().z() - 0.01)));
  // The other objects are the clean sequence's, in the same order.
  REQUIRE(clean.scene->objects().size() + 1 == realistic.scene->objects().size());
  for (size_t k = 0; k < clean.scene->objects().size(); ++k)
    CHECK(clean.scene->objects()[k].isApprox(realistic.scene->objects()[k]));
}
