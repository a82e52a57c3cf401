// `crvios asl2bag DIR OUT.bag`: an ASL folder as a ROS 1 bag in EuRoC's
// layout; and bag input for `crvios run` (built with ROS only).
#include "command.hpp"
#include "crvios/host/profile/profile.hpp"
#include "crvios/ros/bag.hpp"

#include <iostream>

namespace {

// Before main: every command of this executable reads bags.
const bool kBagsRegistered = (crvios::bag::register_bag_reader(), true);

struct Args {
  std::string asl, out, profile;
  bool mono = false;
};

int convert(const Args& args) {
  crvios::bag::WriteOptions options;
  if (!args.profile.empty()) {
    const crvios::profile::Profile profile = crvios::profile::load_profile(args.profile);
    const auto& t = profile.dataset.topics;
    options.topics = {t.cam0, t.cam1, t.imu, t.groundtruth};
    options.cameras = profile.dataset.cameras;
  }
  if (args.mono) options.cameras = 1;
  const crvios::bag::WriteStats stats = crvios::bag::write_bag_from_asl(args.asl, args.out, options);
  std::cout << args.out << ": " << stats.frames << " frames on " << options.topics.cam0
            << (options.cameras == 2 ? " and " + options.topics.cam1 : std::string()) << ", " << stats.imu_samples
            << " IMU samples on " << options.topics.imu << ", " << stats.groundtruth_poses << " ground truth poses"
            << (stats.groundtruth_poses > 0
                    ? " on " + (options.topics.groundtruth.empty() ? options.default_groundtruth_topic
                                                                   : options.topics.groundtruth)
                    : std::string())
            << "\n";
  return 0;
}

}  // namespace

CRVIOS_COMMAND(62, [](CLI::App& app) -> std::function<int()> {
  (void)kBagsRegistered;
  auto args = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand("asl2bag", "Write an ASL folder as a ROS 1 bag in EuRoC's layout");
  sub->add_option("dataset", args->asl, "ASL folder (holding mav0/)")->required();
  sub->add_option("bag", args->out, "Bag to write (*.bag)")->required();
  sub->add_option("--profile", args->profile, "Take the topics (dataset.topics) and cameras from this profile");
  sub->add_flag("--mono", args->mono, "cam0 only");
  return [args] { return convert(*args); };
});
