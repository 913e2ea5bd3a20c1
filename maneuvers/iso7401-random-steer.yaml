# Random steering input (ISO 7401 frequency response with a random input).
type: iso7401-random-steer
title: Random steering input (frequency response)
standard: ISO 7401:2011 Road vehicles - Lateral transient response test methods - Open-loop test methods (random input)
validation_standard: ISO 22140 (validation of simulation against physical tests, lateral transient response)
status: planned
description: >
  The driver applies an irregular steering input covering the frequency band of interest at
  constant speed; the transfer functions are estimated from cross and auto spectra and used
  where the coherence is high enough. Not part of table 3.1 of the seed.
classification:
  input: [open-loop]
  domain: [frequency]
  application: [fundamental]
  response: [stochastic]
  performed_by: {driver: primary, robot: secondary}
signals:
  input: steering_wheel_angle
  required: [time, steering_wheel_angle]
  optional: [yaw_rate, lateral_acceleration, speed, road_wheel_angle, side_slip_angle]
defaults:
  sample_time: 0.01 s
  coherence_threshold: 0.9
  overlap: 50 %
  frequency_range: [0.1 Hz, 4 Hz]
metrics:
  transfer_function_gain: {title: Gain of the transfer function over frequency, unit: signal/input}
  transfer_function_phase: {title: Phase of the transfer function over frequency, unit: rad}
  validity_frequency: {title: Highest frequency up to which the simulation stays inside, unit: Hz}
