# Double lane change (ISO 3888-1), Kutluay (2012) section 4.5.1.
type: iso3888-1-double-lane-change
title: Double lane change
standard: ISO 3888-1:2018 Passenger cars - Test track for a severe lane-change manoeuvre - Part 1 Double lane-change
seed: Kutluay (2012), section 4.5.1
status: planned
description: >
  The driver follows a cone track with two lane changes. The runs are split at the middle:
  entry steady state (A), last extremum before the middle (B), first extremum after it (C);
  each half is aligned separately, with a cross-correlation lag per half (eq. 4.10). Times and
  values of the four extrema, output/input peak ratios and their ratio are compared.
classification:
  input: [closed-loop]
  domain: [time]
  application: [purpose-dependent]
  response: [transient]
  performed_by: {driver: primary, robot: not-possible}
signals:
  input: steering_wheel_angle
  required: [time, steering_wheel_angle]
  optional: [yaw_rate, lateral_acceleration, speed, road_wheel_angle, side_slip_angle]
defaults:
  sample_time: 0.01 s
metrics:
  extremum_time: {title: Times of the four extrema, unit: s}
  extremum_value: {title: Values of the four extrema, unit: signal}
  cross_correlation_lag: {title: Lag per half from the cross-correlation (eq. 4.10), unit: s}
  peak_ratio: {title: Output peak per input peak, unit: signal/input}
  edz: {title: Experimental data zone, unit: signal}
