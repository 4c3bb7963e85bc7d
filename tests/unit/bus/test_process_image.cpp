#include "rt/bus/process_image.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace {

TEST(ProcessImage, CurrentConversionRoundsAndSaturates) {
  EXPECT_EQ(rt::bus::amps_to_milliamps(1.9704), 1970);
  EXPECT_EQ(rt::bus::amps_to_milliamps(-0.0006), -1);
  EXPECT_EQ(rt::bus::amps_to_milliamps(1e12), std::numeric_limits<std::int32_t>::max());
  EXPECT_EQ(rt::bus::amps_to_milliamps(std::nan("")), 0);
  EXPECT_DOUBLE_EQ(rt::bus::milliamps_to_amps(-2500), -2.5);
}

TEST(ProcessImage, PositionConversionIsNanometres) {
  EXPECT_EQ(rt::bus::metres_to_nanometres(25e-6), 25000);
  EXPECT_EQ(rt::bus::metres_to_nanometres(-3e-4), -300000);
  EXPECT_NEAR(rt::bus::nanometres_to_metres(-300000), -3e-4, 1e-18);
}

TEST(ProcessImage, EncoderWrapsIntoOneRevolution) {
  EXPECT_EQ(rt::bus::radians_to_encoder_counts(0.0), 0u);
  EXPECT_EQ(rt::bus::radians_to_encoder_counts(M_PI), 32768u);
  EXPECT_EQ(rt::bus::radians_to_encoder_counts(-M_PI / 2), 49152u);
  EXPECT_EQ(rt::bus::radians_to_encoder_counts(2 * M_PI * 7 + M_PI / 2), 16384u);
  EXPECT_NEAR(rt::bus::encoder_counts_to_radians(16384), M_PI / 2, 1e-12);
}

}  // namespace
