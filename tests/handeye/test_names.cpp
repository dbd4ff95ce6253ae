// Choices by name: the hand-eye method and the robust loss read from and
// written to their names (x_from_string / to_string), unknown names refused
// with the names and a did-you-mean.
#include <gtest/gtest.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/robust_loss.hpp"
#include "metrobot/handeye/handeye.hpp"

using namespace metrobot;

TEST(HandEyeNames, MethodAndLossRoundTripTheirNames) {
  for (const std::string& n : handeye::method_names()) EXPECT_EQ(handeye::to_string(handeye::method_from_string(n)), n);
  EXPECT_EQ(handeye::method_names(), (std::vector<std::string>{"park", "daniilidis", "shah", "refined"}));
  EXPECT_EQ(handeye::method_from_string("shah"), handeye::Method::Shah);
  for (const std::string& n : robust_loss_names()) EXPECT_EQ(to_string(robust_loss_from_string(n)), n);
  EXPECT_EQ(robust_loss_from_string("cauchy"), RobustLoss::Cauchy);
  EXPECT_EQ(std::string(to_string(RobustLoss::Huber)), "huber");
}

TEST(HandEyeNames, UnknownNamesAreRefusedWithADidYouMean) {
  try {
    handeye::method_from_string("danilidis", "--method");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "--method");
    EXPECT_EQ(e.value(), "danilidis");
    EXPECT_NE(e.message().find("did you mean 'daniilidis'"), std::string::npos) << e.message();
    EXPECT_NE(e.message().find("park, daniilidis, shah or refined"), std::string::npos) << e.message();
  }
  try {
    robust_loss_from_string("hubr");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "robust_loss");
    EXPECT_NE(e.message().find("did you mean 'huber'"), std::string::npos) << e.message();
  }
  try {
    robust_loss_from_string("l1", "--loss");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "--loss");
    EXPECT_EQ(e.message().find("did you mean"), std::string::npos) << e.message();
  }
}
