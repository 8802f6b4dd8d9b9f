// Every queue between components, declared once here so that a consumer includes interfaces/,
// never its producer's header. Each line says who pushes, who pops, and what an overflow does.
// Capacities are compile-time (static allocation); every overflow is counted by the queue and
// reaches the status message's queue_overflow count (topology/node_topology).
#pragma once

#include "interfaces/messages.hpp"
#include "interfaces/spsc_queue.hpp"

namespace strapdown {

// set_reset_sequencer -> sensor_acquisition. Replace latest: the newest measurement wins.
using MeasurementQueue = SpscQueue<SetResetMeasurement, 4, OverflowPolicy::kReplaceLatest>;

// sensor_acquisition -> attitude_heading. Replace latest: the newest sample wins.
using SampleQueue = SpscQueue<SensorSample, 4, OverflowPolicy::kReplaceLatest>;

// attitude_heading -> geomagnetic_monitor -> accel_monitor -> output_publisher (one queue per
// hop). Replace latest: a consumer only ever wants the newest solution.
using SolutionQueue = SpscQueue<AttitudeSolution, 4, OverflowPolicy::kReplaceLatest>;

// Taps: copies for a consumer beside the pipeline, wired only when that consumer exists (the
// topology passes the producer a null tap otherwise), drained by it every frame.
// sensor_acquisition -> the calibration collector (can_calibration_service): every raw
// (uncalibrated) sample, exactly as attitude_heading receives it. Replace latest.
using RawSampleTapQueue = SpscQueue<SensorSample, 4, OverflowPolicy::kReplaceLatest>;
// output_publisher -> can_calibration_service: the solution as published this frame (what the
// "at rest" check of a calibration start judges). Replace latest.
using PublishedSolutionTapQueue = SpscQueue<AttitudeSolution, 4, OverflowPolicy::kReplaceLatest>;
// attitude_heading -> can_calibration_service: the compass heading without the stored swing
// deviation (what a compass swing over CAN averages at each point). Replace latest.
using CompassHeadingTapQueue = SpscQueue<CompassHeading, 4, OverflowPolicy::kReplaceLatest>;

}  // namespace strapdown
