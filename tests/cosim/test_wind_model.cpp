#include <gtest/gtest.h>

#include "wind_model.hpp"

namespace ecoflight {
namespace {

TEST(WindModel, SteadyWithoutGusts) {
  WindConfig c;
  c.steady_x_mps = 2.0;
  c.steady_z_mps = -0.5;
  const WindModel w(c);
  EXPECT_EQ(w.at(0.0), Eigen::Vector3d(2.0, 0.0, -0.5));
  EXPECT_EQ(w.at(123.0), Eigen::Vector3d(2.0, 0.0, -0.5));
}

TEST(WindModel, OneCosineGustShape) {
  WindConfig c;
  c.gust_model = "one_cosine";
  c.gust_amplitude_mps = 4.0;
  c.gust_direction_x = 0.0;
  c.gust_direction_y = 2.0;  // normalised to +y
  c.gust_start_s = 10.0;
  c.gust_length_s = 2.0;
  const WindModel w(c);
  EXPECT_EQ(w.at(9.99).norm(), 0.0);
  EXPECT_NEAR(w.at(11.0).y(), 4.0, 1e-12);  // peak in the middle
  EXPECT_NEAR(w.at(10.5).y(), 2.0, 1e-12);  // half way up
  EXPECT_EQ(w.at(12.0).norm(), 0.0);         // single gust
  EXPECT_EQ(w.at(11.0).x(), 0.0);
}

TEST(WindModel, RepeatedRandomGustsAreReproducibleAndSeedDependent) {
  WindConfig c;
  c.gust_model = "one_cosine";
  c.gust_amplitude_mps = 5.0;
  c.gust_start_s = 1.0;
  c.gust_length_s = 1.0;
  c.gust_period_s = 3.0;
  c.gust_random_amplitude = true;
  c.gust_seed = 11;
  const WindModel a(c), b(c);
  c.gust_seed = 12;
  const WindModel other(c);
  bool differs = false;
  for (int i = 0; i < 40; ++i) {
    const double t = 1.5 + 3.0 * i;  // gust peaks
    EXPECT_EQ(a.at(t), b.at(t));
    EXPECT_LE(a.at(t).norm(), 5.0);
    EXPECT_GE(a.at(t).x(), 0.0);
    if (a.at(t) != other.at(t)) differs = true;
  }
  EXPECT_TRUE(differs);
  EXPECT_NE(a.gust_scale(0), a.gust_scale(1));
  // Lazily drawn scales do not depend on the order of queries.
  const WindModel fresh(WindConfig{c.steady_x_mps, 0, 0, "one_cosine", 5.0, 1, 0, 0, 1.0, 1.0, 3.0, true, 11});
  const double late = fresh.gust_scale(30);
  EXPECT_EQ(late, a.gust_scale(30));
}

}  // namespace
}  // namespace ecoflight
