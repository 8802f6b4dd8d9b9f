// Every unit constant, once. Field in gauss inside the pipeline (the note's unit, residuals in
// mG), nT only at the geomagnetic model's boundary; angles in degrees at interfaces and radians
// inside the maths; time in integer nanoseconds (TimeNs, interfaces/clock_port.hpp).
#pragma once

#include <cstdint>
#include <numbers>

namespace strapdown {

// Magnetic field.
inline constexpr double kNtPerGauss = 100000.0;   // 1 G = 1e5 nT
inline constexpr double kMgPerGauss = 1000.0;     // 1 G = 1000 mG

// Angles.
inline constexpr double kDegPerRad = 180.0 / std::numbers::pi;
inline constexpr double kRadPerDeg = std::numbers::pi / 180.0;

// Time, in the nanoseconds of TimeNs.
inline constexpr std::int64_t kNsPerSecond = 1'000'000'000;
inline constexpr std::int64_t kNsPerMs = 1'000'000;
inline constexpr std::int64_t kNsPerUs = 1'000;

}  // namespace strapdown
