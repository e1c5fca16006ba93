#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "optim/param_space.hpp"

namespace nw::optim {
namespace {

// the message of the ParamError thrown by f ("" if none)
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const ParamError& e) {
    return e.what();
  }
  return "";
}

ParamSpace example() {
  return ParamSpace({Parameter::free("k_y_in", 0.0, 2.0), Parameter::fixed_at("eta_n", 0.5),
                     Parameter::free("theta_ref", -0.2, 0.3)});
}

TEST(ParamSpace, MapsNormalisedToPhysicalAndBack) {
  const ParamSpace s = example();
  EXPECT_EQ(s.size(), 3u);
  EXPECT_EQ(s.dimension(), 2u);
  EXPECT_EQ(s.free_names(), (std::vector<std::string>{"k_y_in", "theta_ref"}));
  EXPECT_EQ(s.index_of("theta_ref"), 2u);

  const std::vector<double> x01{0.25, 1.0};
  const std::vector<double> phys = s.to_physical(x01);
  ASSERT_EQ(phys.size(), 3u);
  EXPECT_DOUBLE_EQ(phys[0], 0.5);
  EXPECT_EQ(phys[1], 0.5);  // fixed value filled in
  EXPECT_DOUBLE_EQ(phys[2], 0.3);
  const std::vector<double> back = s.to_normalised(phys);
  EXPECT_NEAR(back[0], 0.25, 1e-15);
  EXPECT_NEAR(back[1], 1.0, 1e-15);

  // the bounds are reached exactly
  EXPECT_EQ(s.to_physical(std::vector<double>{0.0, 0.0})[2], -0.2);
  EXPECT_EQ(s.to_physical(std::vector<double>{1.0, 1.0})[0], 2.0);
}

TEST(ParamSpace, RejectsInvalidDefinitions) {
  EXPECT_NE(error_of([] { ParamSpace({Parameter::free("", 0, 1)}); }).find("empty"),
            std::string::npos);
  EXPECT_NE(error_of([] { ParamSpace({Parameter::free("a,b", 0, 1)}); }).find("'a,b'"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              ParamSpace({Parameter::free("a", 0, 1), Parameter::free("a", 0, 2)});
            }).find("duplicate"),
            std::string::npos);
  const std::string inverted = error_of([] { ParamSpace({Parameter::free("gain", 2.0, 1.0)}); });
  EXPECT_NE(inverted.find("'gain'"), std::string::npos) << inverted;
  EXPECT_NE(inverted.find("[2, 1]"), std::string::npos) << inverted;
  EXPECT_FALSE(error_of([] { ParamSpace({Parameter::free("g", 1.0, 1.0)}); }).empty());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(error_of([&] { ParamSpace({Parameter::free("g", nan, 1.0)}); }).empty());
  EXPECT_FALSE(error_of([&] { ParamSpace({Parameter::free("g", 0.0, inf)}); }).empty());
  EXPECT_FALSE(error_of([&] { ParamSpace({Parameter::fixed_at("g", nan)}); }).empty());
  const std::string outside =
      error_of([] { ParamSpace({Parameter{"g", 0.0, 1.0, 3.0}}); });
  EXPECT_NE(outside.find("fixed value 3 outside its bounds [0, 1]"), std::string::npos) << outside;
}

TEST(ParamSpace, ValidationNamesParameterValueAndRange) {
  const ParamSpace s = example();
  const std::string msg = error_of([&] { s.validate(std::vector<double>{2.5, 0.5, 0.0}); });
  EXPECT_NE(msg.find("'k_y_in'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("2.5"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[0, 2]"), std::string::npos) << msg;

  const std::string fixed = error_of([&] { s.validate(std::vector<double>{1.0, 0.6, 0.0}); });
  EXPECT_NE(fixed.find("fixed at 0.5"), std::string::npos) << fixed;

  const std::string size = error_of([&] { s.validate(std::vector<double>{1.0}); });
  EXPECT_NE(size.find("1 entries"), std::string::npos) << size;
}

TEST(ParamSpace, RejectsNaN) {
  const ParamSpace s = example();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::string phys = error_of([&] { s.validate(std::vector<double>{nan, 0.5, 0.0}); });
  EXPECT_NE(phys.find("'k_y_in'"), std::string::npos) << phys;
  EXPECT_NE(phys.find("NaN"), std::string::npos) << phys;
  const std::string norm = error_of([&] { s.to_physical(std::vector<double>{0.5, nan}); });
  EXPECT_NE(norm.find("'theta_ref'"), std::string::npos) << norm;
  EXPECT_NE(norm.find("[0, 1]"), std::string::npos) << norm;
  EXPECT_THROW(s.to_physical(std::vector<double>{0.5, 1.0000001}), ParamError);
  EXPECT_THROW(s.to_physical(std::vector<double>{-1e-300, 0.5}), ParamError);
  EXPECT_THROW(s.to_physical(std::vector<double>{0.5}), ParamError);
  EXPECT_THROW(s.index_of("nope"), ParamError);
}

}  // namespace
}  // namespace nw::optim
