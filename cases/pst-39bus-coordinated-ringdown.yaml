# Nonlinear ring-down of the trip of line 1-39 on the IEEE 39-bus New England system with the
# coordinated PSSs of pst-39bus-coordinated-damping.yaml (docs/pst-cases.md section 9): the
# same plant (turbine-governors on every machine) and four conditions, the three PSSs that
# case designs (G9, G7, G3, each from its own speed; data/pst-39bus-coordinated-pss.npz,
# written by that case's run: smallest specification margin +0.0010) given as the controller,
# verified again, then simulated on the nonlinear DAE (scipy-dae), open and closed loop: line
# 1-39 tripped at 1 s from the all-lines equilibrium, 30 s. G10 (the New York equivalent) then
# hangs on line 9-39 alone and the inter-area mode falls to 0.38 Hz at 1.15 %. Each window
# (1.5-30 s) is compared with the line-1-39-out operating point's linear model and with the
# post-trip plant linearised on the simulated trajectory.
# Outcome (section 9): both runs complete the 30 s; the local 0.9-1.0 Hz mode agrees within
# 0.1 points; G10's slow swing is identified more damped than predicted (closed loop 6.35 %
# against 5.10 %).
#
#   tcscframe run cases/pst-39bus-coordinated-ringdown.yaml --out runs/pst-39bus-coordinated-ringdown
name: pst-39bus-coordinated-ringdown
description: >
  The coordinated PSSs (G9, G7, G3) of pst-39bus-coordinated-damping.yaml in nonlinear
  simulations of the trip of line 1-39, open and closed loop, with the identified damping of
  each ring-down against the linear prediction.
plant:
  name: pst-case
  parameters:
    file: datane
    q_limits: true
    overrides:
      # datane.m's exciters; G5's DC1 regulator limits widened from +-10 to +-50 pu: at +10 %
      # load its steady state needs VR = 36.5 pu (Efd = 4.5 pu on the steep part of its
      # saturation curve), beyond the file's limit, where PST's exc_dc12 stops
      exc_con:
      - [1, 1, 0, 5.00, 0.060, 0, 0, 5, -5, -0.05, 0.25, 1.7, 0.5, 3, 2.0, 0, 0.04, 1.000]
      - [1, 2, 0, 6.20, 0.050, 0, 0, 5, -5, 0.63, 0.410, 3, 0.66, 4, 0.88, 0, 0.06, 0.500]
      - [1, 3, 0, 5.00, 0.060, 0, 0, 5, -5, -0.02, 0.500, 3, 0.13, 4, 0.34, 0, 0.08, 1.000]
      - [1, 4, 0, 5.00, 0.060, 0, 0, 5, -5, -0.05, 0.500, 3, 0.08, 4, 0.31, 0, 0.08, 1.000]
      - [1, 5, 0, 40.00, 0.020, 0, 0, 50, -50, -0.04, 0.785, 3, 0.03, 4, 0.91, 0, 0.03, 1.000]
      - [1, 6, 0, 5.00, 0.020, 0, 0, 5, -5, 1.00, 0.471, 3, 0.08, 4, 0.25, 0, 0.08, 1.25]
      - [1, 7, 0, 40.00, 0.020, 0, 0, 6.5, -6.5, 1.00, 0.730, 3, 0.03, 4, 0.74, 0, 0.03, 1.000]
      - [1, 8, 0, 5.00, 0.020, 0, 0, 5, -5, -0.05, 0.528, 3, 0.09, 4, 0.28, 0, 0.09, 1.260]
      - [1, 9, 0, 40.00, 0.020, 0, 0, 10.5, -10.5, 1.00, 1.400, 3, 0.03, 4, 0.85, 0, 0.03, 1.000]
      # turbine-governors on all ten machines (a modelling choice of the case, not in datane.m):
      # PST's tg (tg.m) with the turbine data of PST's d2asbeg.m (T_s 0.1, T_c 0.5, T_3 0,
      # T_4 1.25, T_5 5 s: servo, governor, reheat) and a 5 % droop (1/R = 20 pu on the
      # 1000 MVA machine base); T_max 1.5 pu, above every condition's output (at most 1.12)
      tg_con:
      - [1,  1, 1, 20, 1.5, 0.1, 0.5, 0, 1.25, 5]
      - [1,  2, 1, 20, 1.5, 0.1, 0.5, 0, 1.25, 5]
      - [1,  3, 1, 20, 1.5, 0.1, 0.5, 0, 1.25, 5]
      - [1,  4, 1, 20, 1.5, 0.1, 0.5, 0, 1.25, 5]
      - [1,  5, 1, 20, 1.5, 0.1, 0.5, 0, 1.25, 5]
      - [1,  6, 1, 20, 1.5, 0.1, 0.5, 0, 1.25, 5]
      - [1,  7, 1, 20, 1.5, 0.1, 0.5, 0, 1.25, 5]
      - [1,  8, 1, 20, 1.5, 0.1, 0.5, 0, 1.25, 5]
      - [1,  9, 1, 20, 1.5, 0.1, 0.5, 0, 1.25, 5]
      - [1, 10, 1, 20, 1.5, 0.1, 0.5, 0, 1.25, 5]
    areas: {New-England: [1, 2, 3, 4, 5, 6, 7, 8, 9], New-York: [10]}
    inputs: [G9.Vref, G7.Vref, G3.Vref]
    outputs: [G9.omega, G7.omega, G3.omega]
lineariser:
  name: analytic
operating_points:
  - name: all-lines
  - name: line-1-39-out
    parameters: {lines_out: ["1-39"]}
  - name: load+10%
    parameters: {load_scale: 1.1, generation_scale: 1.1}
  - name: load-10%
    parameters: {load_scale: 0.9, generation_scale: 0.9}
uncertainty:
  name: polytope
  parameters:
    # the PSSs read each machine's own speed: taking speeds relative to a reference machine
    # (the reference-mode removal) would make every signal a wide-area one
    remove_reference_mode: false
controller:
  file: data/pst-39bus-coordinated-pss.npz
  label: full
validation:
  specification: {min_damping_ratio: 0.05}
  lmi: false
  interior_samples: 0
  modes:
    targets:
      - {band_hz: [0.05, 1.0], min_damping_ratio: 0.05}
    others_max_loss: 0.005
    others_floor: 0.04
    band_hz: [0.05, 2.5]
simulation:
  # the trip of line 1-39 from the all-lines condition; each ring-down compared with the
  # line-1-39-out operating point and with the trajectory (the run's controller in the loop)
  name: scipy-dae
  duration: 30.0
  operating_point: all-lines
  events:
    - {time: 1.0, label: "line 1-39 tripped", changes: {lines_out: ["1-39"]}}
  signals: [G10.omega, G1.omega, G9.omega]
  ring_downs:
    - {label: "line 1-39 trip", signal: G10.omega, window_s: [1.5, 30.0], band_hz: [0.3, 0.45],
       operating_point: line-1-39-out}
    - {label: "line 1-39 trip", signal: G1.omega, window_s: [1.5, 30.0], band_hz: [0.8, 1.0],
       operating_point: line-1-39-out}
    - {label: "line 1-39 trip", signal: G10.omega, window_s: [1.5, 30.0], band_hz: [0.3, 0.45],
       operating_point: trajectory}
    - {label: "line 1-39 trip", signal: G1.omega, window_s: [1.5, 30.0], band_hz: [0.8, 1.0],
       operating_point: trajectory}
outputs:
  figures: true
