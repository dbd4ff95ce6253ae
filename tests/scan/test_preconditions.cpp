// The error tiers at the scan library's boundary (issue 11.7): a size
// mismatch between clouds and poses is the calling code's fault (UsageError,
// exit 1 "internal"), not the user's input (InputError, exit 2).
#include <gtest/gtest.h>

#include "metrobot/core/error.hpp"
#include "metrobot/scan/fusion.hpp"
#include "metrobot/scan/registration.hpp"

namespace metrobot::scan {

TEST(ScanPreconditions, MismatchedCloudsAndPosesAreCallerMisuse) {
  Cloud c;
  c.points_m.push_back(Vec3(0, 0, 0.3));
  const std::vector<Cloud> clouds{c, c, c};
  const std::vector<Iso3> poses(2, Iso3::Identity());
  try {
    (void)register_frames(clouds, poses, RegistrationOptions{});
    FAIL() << "accepted 3 clouds with 2 poses";
  } catch (const InputError&) {
    FAIL() << "reported as the user's input";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("3 clouds but 2 poses"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("registration.cpp"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)fuse_clouds(clouds, poses, FusionOptions{}), UsageError);
  // No frames at all stays an input error (a scan that produced nothing).
  EXPECT_THROW((void)register_frames({}, {}, RegistrationOptions{}), InputError);
}

}  // namespace metrobot::scan
