vdspec: 1
project:
  name: Compact car, lateral dynamics
  purpose: Predict yaw rate and lateral acceleration in emergency lane changes at 60-80 km/h.
  confidence: 0.95
options:
  sample_time: 0.02 s
real_events:
  - id: RE-1
    title: Emergency obstacle avoidance on dry asphalt, 60-80 km/h
    text: A pedestrian steps onto the road; the driver swerves.
requirements:
  - id: REQ-1
    title: Steady-state gains at 70 km/h
    text: Yaw-rate and lateral-acceleration gains within the measured 95 % interval plus 5 %.
    derived_from: [RE-1]
  - id: REQ-2
    title: Rise time
    derived_from: [RE-1]
  - id: REQ-3
    title: Overshoot
    derived_from: [RE-1]
  - id: REQ-4
    title: Yaw rate inside the experimental data zone
    derived_from: [RE-1]
  - id: REQ-7
    title: Roll dynamics
    derived_from: [RE-1]
    waived: Roll dynamics are not modelled in this release.
model:
  python: models/single_track.py:simulate
  step_size: 1 ms
  inputs:
    steering_wheel_angle: swa
    speed: {variable: vx, unit: km/h}
  outputs: {yaw_rate: {variable: r, unit: deg/s}, lateral_acceleration: ay}
  parameters: models/single_track_parameters.yaml
maneuvers:
  - id: STEP-70
    type: iso7401-step
    title: Step steer 40 deg at 70 km/h
    runs: data/step_70kph/run*.csv
    channels:
      time: {column: t, unit: s}
      steering_wheel_angle: {column: SWA, unit: deg}
      yaw_rate: {column: YawRate, unit: deg/s}
      lateral_acceleration: {column: Ay, unit: m/s^2}
      speed: {column: vx, unit: km/h}
    analysis:
      steady_state: {window: 500 ms, confidence: 0.9}
      window: [-0.5 s, 3 s]
    criteria:
      - id: C-GAIN
        title: Steady-state gains
        verifies: [REQ-1]
        metric: steady_state_gain
        signals: [yaw_rate, lateral_acceleration]
        compare: [average_of_metrics, metrics_of_average]
        allowance: 5 %
      - id: C-RISE
        verifies: [REQ-2]
        metric: rise_time
        options: {low: 20 %, high: 80 %}
        signals: [yaw_rate, lateral_acceleration]
        allowance: {average_of_metrics: 0.05 s, metrics_of_average: 100 ms}
      - id: C-OVERSHOOT
        verifies: [REQ-3]
        metric: overshoot_ratio
        signals: [yaw_rate]
        compare: [average_of_metrics]
        allowance: 0.1
      - id: C-EDZ
        verifies: [REQ-4]
        metric: edz
        signals: [yaw_rate]
        exclude: [-0.1 s, 0.8 s]
        allowance: 0.5 deg/s
