#include <cmath>
#include <cstring>
#include <limits>

#include <gtest/gtest.h>

#include "optim/optimizer.hpp"

namespace nw::optim {
namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(EncodeDouble, RoundTripsExactly) {
  const double values[] = {0.0,
                           -0.0,
                           1.0,
                           -1.5,
                           0.1,
                           1.0 / 3.0,
                           std::numeric_limits<double>::min(),
                           std::numeric_limits<double>::denorm_min(),
                           std::numeric_limits<double>::max(),
                           -std::numeric_limits<double>::epsilon(),
                           std::numeric_limits<double>::infinity(),
                           -std::numeric_limits<double>::infinity()};
  for (double v : values) {
    const std::string s = encode_double(v);
    EXPECT_TRUE(same_bits(decode_double(s), v)) << s;
  }
  EXPECT_TRUE(std::isnan(decode_double(encode_double(std::nan("")))));
  EXPECT_EQ(encode_double(1.5), "1.8p+0");
}

TEST(EncodeDouble, RejectsMalformedText) {
  EXPECT_THROW(decode_double("", "x"), std::invalid_argument);
  EXPECT_THROW(decode_double("1.8p+0junk", "x"), std::invalid_argument);
  EXPECT_THROW(decode_double("hello", "x"), std::invalid_argument);
  EXPECT_THROW(decode_vector(nlohmann::json::array({1.5}), "v"), std::invalid_argument);
}

TEST(SanitiseCost, NanBecomesInfinity) {
  EXPECT_EQ(sanitise_cost(std::nan("")), std::numeric_limits<double>::infinity());
  EXPECT_EQ(sanitise_cost(2.0), 2.0);
}

}  // namespace
}  // namespace nw::optim
