// The differential-drive agent model (E-puck2 by default): how a
// controller's desired velocity becomes two wheel speeds, and how the wheels
// move the robot. Units: metres, seconds, radians, motor steps.
//
// The conversion (docs/guides/robots.md):
//  1. the heading error e = wrap(atan2(v_d) - heading), in (-pi, pi];
//  2. forward speed u = |v_d| cos(e) / dt when |e| < pi/2, else 0 (the robot
//     turns on the spot first; it never drives backwards);
//  3. turn rate w = heading_gain * e / dt (rad/s);
//  4. wheel speeds u -/+ w * separation / 2 (m/s), in motor steps per second;
//  5. when a wheel exceeds the limit, both are scaled by the same factor, so
//     the curvature of the path is kept and only the speed drops;
//  6. rounded to whole steps per second (what the E-puck2 protocol carries).
#pragma once

#include "entrap/export.hpp"

#include <cstdint>

#include "entrap/vec2.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

struct DiffDriveParams {
  double wheel_radius = 0.0205;     // m (E-puck2)
  double wheel_separation = 0.053;  // m, axle length (E-puck2: 53 mm, 57 mm effective when calibrated)
  double steps_per_turn = 1000.0;   // motor steps per wheel revolution
  double max_wheel_speed = 1000.0;  // steps/s, |left| and |right| at most this (the firmware allows up to ~1100)
  double heading_gain = 0.8;        // fraction of the heading error turned away in one control period (0, 1]
  double wheel_noise = 0.0;         // relative standard deviation of each wheel's actual speed (0: exact)

  // Metres travelled per motor step.
  double metres_per_step() const;
  // Forward speed in m/s with both wheels at the limit.
  double max_forward_speed() const { return max_wheel_speed * metres_per_step(); }
};

// Wheel speeds in motor steps per second (positive: forward).
struct WheelSpeeds {
  std::int16_t left = 0;
  std::int16_t right = 0;
  bool operator==(const WheelSpeeds&) const = default;
};

// Forward speed (m/s) and turn rate (rad/s, counter-clockwise positive).
struct Twist {
  double forward = 0.0;
  double turn = 0.0;
};

// Angle wrapped to (-pi, pi].
double wrap_angle(double a);

// Steps 1-3 above: the twist that follows desired velocity `desired` (metres
// per control period) for a robot with heading `heading` (rad); dt is the
// control period in seconds.
Twist twist_for(const DiffDriveParams& P, Vec2 desired, double heading, double dt);

// Steps 4-6: the wheel speeds of a twist, saturated and quantised.
WheelSpeeds wheels_for(const DiffDriveParams& P, Twist twist);

// The twist that wheel speeds (steps/s, not necessarily whole) produce.
Twist twist_of(const DiffDriveParams& P, double left, double right);

// A planar pose: position (m) and heading (rad).
struct Pose {
  Vec2 position;
  double heading = 0.0;
};

// Exact motion of a differential drive holding `twist` for dt seconds: a
// straight segment when the turn rate is zero, else an arc.
Pose integrate(Pose pose, Twist twist, double dt);

}  // namespace entrap

ENTRAP_PUBLIC_END
