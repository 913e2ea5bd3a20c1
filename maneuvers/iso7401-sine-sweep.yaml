# Sine sweep (ISO 7401 frequency response), Kutluay (2012) section 4.4.
type: iso7401-sine-sweep
title: Sine sweep (frequency response)
standard: ISO 7401:2011 Road vehicles - Lateral transient response test methods - Open-loop test methods (frequency response)
validation_standard: ISO 22140 (validation of simulation against physical tests, lateral transient response)
seed: Kutluay (2012), section 4.4
status: planned
description: >
  Sinusoidal steering with continuously increasing frequency at constant speed. Each sweep is
  cut at zero crossings, zero-padded to one length, windowed with a composite 50 %-overlap Hann
  window and transformed; the complex transfer function is averaged over runs (real and
  imaginary parts) and its gain and phase intervals come from their spread. Only the band with
  coherence above the threshold is used; the validity limit is the highest frequency up to
  which the simulation stays inside.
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
  gain_at_1hz: {title: Gain at 1 Hz (reference for the percent allowance), unit: signal/input}
  validity_frequency: {title: Highest frequency up to which the simulation stays inside, unit: Hz}
