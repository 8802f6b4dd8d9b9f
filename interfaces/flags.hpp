// Every flag the pipeline raises, in one place. A flag is one bit of a FlagWord; the bit
// positions are a contract (solution.csv `flags`, the CAN status frame), so bits are only ever
// added, never renumbered.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

namespace strapdown {

using FlagWord = std::uint32_t;

namespace flag {
// Each bit has one owner, named first: the only component that decides it. Bits are set on the
// message a component produces and never cleared downstream (a later stage only adds bits).
// Sensor validity
inline constexpr FlagWord kMagSaturated = 1u << 0;    // sensor_acquisition: a magnetometer count at or near an ADC rail
inline constexpr FlagWord kMagNotFinite = 1u << 1;    // sensor_acquisition: NaN or infinity in the field
inline constexpr FlagWord kMagStuck = 1u << 2;        // sensor_acquisition: an axis repeated the same value N times
inline constexpr FlagWord kMagOutOfRange = 1u << 3;   // sensor_acquisition: |field| beyond the physical limits
inline constexpr FlagWord kAccSaturated = 1u << 4;    // sensor_acquisition
inline constexpr FlagWord kAccNotFinite = 1u << 5;    // sensor_acquisition
inline constexpr FlagWord kAccStuck = 1u << 6;        // sensor_acquisition
inline constexpr FlagWord kAccOutOfRange = 1u << 7;   // sensor_acquisition
inline constexpr FlagWord kTempInvalid = 1u << 8;     // sensor_acquisition: temperature not finite, stuck or out of range
inline constexpr FlagWord kStrapFault = 1u << 9;      // set_reset_sequencer: the strap driver failed
inline constexpr FlagWord kAdcFault = 1u << 10;       // set_reset_sequencer: an ADC conversion failed
inline constexpr FlagWord kOffsetDrift = 1u << 11;    // set_reset_sequencer: offset moved beyond its limit
// kNoSample: "no new data for this frame". sensor_acquisition raises it when the port gave no
// sample; attitude_heading and output_publisher raise the same bit only when nothing reached
// them (an input queue empty), so a stale value is never passed on as new. Never cleared.
inline constexpr FlagWord kNoSample = 1u << 12;
// Heading validity
inline constexpr FlagWord kPitchLimit = 1u << 13;     // attitude_heading: |pitch| near 90 deg, heading undefined
inline constexpr FlagWord kAccelGate = 1u << 14;      // accel_monitor: | |a| - 1 g | above threshold
inline constexpr FlagWord kTurnGate = 1u << 15;       // accel_monitor: |heading rate| or |dip rate| above threshold, or not known yet
inline constexpr FlagWord kHoldOff = 1u << 16;        // accel_monitor: gates quiet, waiting out the hold time
                                                      // (heading; and attitude, after a tilt gate)
inline constexpr FlagWord kMagDisturbance = 1u << 17; // geomagnetic_monitor: field strength or dip disagrees with model
inline constexpr FlagWord kBlackout = 1u << 18;       // geomagnetic_monitor: horizontal intensity < 2000 nT
inline constexpr FlagWord kCaution = 1u << 19;        // geomagnetic_monitor: horizontal intensity 2000-6000 nT
// Node condition
inline constexpr FlagWord kUncalibrated = 1u << 20;   // attitude_heading: identity calibration in use
inline constexpr FlagWord kModelExpired = 1u << 21;   // geomagnetic_monitor: date outside the model window
inline constexpr FlagWord kNoPosition = 1u << 22;     // geomagnetic_monitor: no model or no fix, no true heading
// Rate gyro validity
inline constexpr FlagWord kGyroSaturated = 1u << 23;  // sensor_acquisition: a gyro count at or near an ADC rail
inline constexpr FlagWord kGyroNotFinite = 1u << 24;  // sensor_acquisition: NaN or infinity in the rate
inline constexpr FlagWord kGyroStuck = 1u << 25;      // sensor_acquisition: every axis repeated the same value N times
inline constexpr FlagWord kGyroOutOfRange = 1u << 26; // sensor_acquisition: |rate| on an axis beyond gyro.max_dps
// AHRS: the heading mode on the bus. ahrs set: attitude and heading are gyro-stabilised; with
// heading_free also set the heading runs free on the gyro (not slaved to the compass).
inline constexpr FlagWord kAhrs = 1u << 27;           // ahrs: AHRS mode, gyro-stabilised solution
inline constexpr FlagWord kHeadingFree = 1u << 28;    // ahrs: heading from the gyro alone (not slaved)
inline constexpr FlagWord kFreeLimit = 1u << 29;      // ahrs: free longer than ahrs.free_heading_limit_s
inline constexpr FlagWord kAhrsAligning = 1u << 30;   // ahrs: gyro present, filter not yet aligned

// Masks: which flags make which output invalid.
inline constexpr FlagWord kMagFaults = kMagSaturated | kMagNotFinite | kMagStuck | kMagOutOfRange |
                                       kStrapFault | kAdcFault | kOffsetDrift;
inline constexpr FlagWord kAccFaults = kAccSaturated | kAccNotFinite | kAccStuck | kAccOutOfRange |
                                       kAdcFault;
// Compass-only pitch and roll: the accelerometer is the only vertical, and it is none while
// accelerated or turning (a coordinated turn reads level). accel_monitor also holds the attitude
// invalid for the hold time after these (kHoldOff is then set too: the attitude's hold is part of
// the heading's, which magnetic conditions can only lengthen).
inline constexpr FlagWord kAttitudeInvalidating = kAccFaults | kNoSample | kAccelGate | kTurnGate;
inline constexpr FlagWord kHeadingInvalidating = kMagFaults | kAccFaults | kNoSample | kPitchLimit |
                                                 kAccelGate | kTurnGate | kHoldOff |
                                                 kMagDisturbance | kBlackout;
inline constexpr FlagWord kTrueHeadingInvalidating = kHeadingInvalidating | kNoPosition;
inline constexpr FlagWord kGyroFaults = kGyroSaturated | kGyroNotFinite | kGyroStuck | kGyroOutOfRange;
}  // namespace flag

struct FlagName {
  FlagWord bit;
  std::string_view name;
};

inline constexpr std::array<FlagName, 31> kFlagNames{{
    {flag::kMagSaturated, "mag_saturated"},     {flag::kMagNotFinite, "mag_not_finite"},
    {flag::kMagStuck, "mag_stuck"},             {flag::kMagOutOfRange, "mag_out_of_range"},
    {flag::kAccSaturated, "acc_saturated"},     {flag::kAccNotFinite, "acc_not_finite"},
    {flag::kAccStuck, "acc_stuck"},             {flag::kAccOutOfRange, "acc_out_of_range"},
    {flag::kTempInvalid, "temp_invalid"},       {flag::kStrapFault, "strap_fault"},
    {flag::kAdcFault, "adc_fault"},             {flag::kOffsetDrift, "offset_drift"},
    {flag::kNoSample, "no_sample"},             {flag::kPitchLimit, "pitch_limit"},
    {flag::kAccelGate, "accel_gate"},           {flag::kTurnGate, "turn_gate"},
    {flag::kHoldOff, "hold_off"},               {flag::kMagDisturbance, "mag_disturbance"},
    {flag::kBlackout, "blackout"},              {flag::kCaution, "caution"},
    {flag::kUncalibrated, "uncalibrated"},      {flag::kModelExpired, "model_expired"},
    {flag::kNoPosition, "no_position"},         {flag::kGyroSaturated, "gyro_saturated"},
    {flag::kGyroNotFinite, "gyro_not_finite"},  {flag::kGyroStuck, "gyro_stuck"},
    {flag::kGyroOutOfRange, "gyro_out_of_range"}, {flag::kAhrs, "ahrs"},
    {flag::kHeadingFree, "heading_free"},       {flag::kFreeLimit, "free_limit"},
    {flag::kAhrsAligning, "ahrs_aligning"},
}};

}  // namespace strapdown
