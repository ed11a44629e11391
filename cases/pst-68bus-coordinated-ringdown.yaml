# Nonlinear ring-downs of the coordinated PSS design of pst-68bus-coordinated-damping.yaml
# (docs/pst-cases.md section 8.1): the same plant and four conditions, the three PSSs that case
# designs (G9, G5, G8, each from its own speed; data/pst-68bus-coordinated-pss.npz, written by
# that case's run on main 91e9145: smallest specification margin +0.0007) given as the
# controller, verified again, then simulated on the nonlinear DAE (scipy-dae), open and closed
# loop: a 200 ms pulse of the bus-20 load (+10 %) at the all-lines condition, then the trip of
# line 8-9 at 15 s. Each ring-down's matrix-pencil damping is compared with the linear model of
# the condition it rings down at (all lines; line 8-9 out, or the trajectory). A case of its own because the two
# 35 s simulations take about a minute of wall time, as long as the design is meant to take.
# Each window compares every mode in its band that the signal observes with the identified mode
# paired with it; after the trip against the line-8-9-out operating point and against the
# post-trip plant linearised on the simulated trajectory (the tripped system keeps its
# exciter references and mechanical powers and drifts: it is not at that load flow).
# Outcome (section 8.1): within 0.5 points: G9's 0.39, 0.63 Hz (open loop) and 0.65 Hz (closed
# loop) after the pulse, the open loop's 0.37 Hz after the trip on the trajectory (+0.15;
# -0.48 at line-8-9-out), and G13-G16's 0.50 and 0.54 Hz modes after the trip, open and
# closed loop, from the four speeds fitted jointly on the trajectory averaged over the window
# (+0.36/-0.02 open, -0.35/-0.05 closed from 15.5 s; G14's speed alone gave -0.62/-0.88 and
# -0.10/+6.0). Not: from 20 s the closed loop's 0.54 Hz mode (+0.96; its poles move along
# the trajectory), against line-8-9-out the closed loop's 0.50 Hz mode (-0.71), and the
# closed loop's 11.9-21 % damped 0.41 Hz mode (-1.2 points after the pulse, not identified
# after the trip: out of reach of identification from one speed, also on the linear
# response).
#
#   tcscframe run cases/pst-68bus-coordinated-ringdown.yaml --out runs/pst-68bus-coordinated-ringdown
name: pst-68bus-coordinated-ringdown
description: >
  The coordinated PSSs (G9, G5, G8) of pst-68bus-coordinated-damping.yaml in nonlinear
  simulations of a load pulse and of the trip of line 8-9, open and closed loop, with the
  identified damping of each ring-down against the linear prediction.
plant:
  name: pst-case
  parameters:
    file: data16m
    overrides:
      exc_con:
      - [1, 1, 0, 30, 0.02, 0, 0, 10, -10, 1, 0.785, 3.9267, 0.07, 5.2356, 0.91, 0.03, 1]
      - [1, 2, 0, 30, 0.02, 0, 0, 10, -10, 1, 0.785, 3.9267, 0.07, 5.2356, 0.91, 0.03, 1]
      - [1, 3, 0, 30, 0.02, 0, 0, 10, -10, 1, 0.785, 3.9267, 0.07, 5.2356, 0.91, 0.03, 1]
      - [1, 4, 0, 30, 0.02, 0, 0, 10, -10, 1, 0.785, 3.9267, 0.07, 5.2356, 0.91, 0.03, 1]
      - [1, 5, 0, 30, 0.02, 0, 0, 10, -10, 1, 0.785, 3.9267, 0.07, 5.2356, 0.91, 0.03, 1]
      - [1, 6, 0, 30, 0.02, 0, 0, 10, -10, 1, 0.785, 3.9267, 0.07, 5.2356, 0.91, 0.03, 1]
      - [1, 7, 0, 30, 0.02, 0, 0, 10, -10, 1, 0.785, 3.9267, 0.07, 5.2356, 0.91, 0.03, 1]
      - [1, 8, 0, 30, 0.02, 0, 0, 10, -10, 1, 0.785, 3.9267, 0.07, 5.2356, 0.91, 0.03, 1]
      - [1, 9, 0, 30, 0.02, 0, 0, 10, -10, 1, 0.785, 3.9267, 0.07, 5.2356, 0.91, 0.03, 1]
      pss_con: []
    areas: {NETS: [1, 2, 3, 4, 5, 6, 7, 8, 9], NYPS: [10, 11, 12, 13], area-3: [14],
            area-4: [15], area-5: [16]}
    inputs: [G9.Vref, G5.Vref, G8.Vref]
    outputs: [G9.omega, G5.omega, G8.omega]
lineariser:
  name: analytic
operating_points:
  - name: all-lines
  - name: line-8-9-out
    parameters: {lines_out: ["8-9"]}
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
  file: data/pst-68bus-coordinated-pss.npz
  label: full
validation:
  specification: {min_damping_ratio: 0.05}
  lmi: false
  interior_samples: 0
  modes:
    targets:
      - {band_hz: [0.3, 0.45], kind: inter-area, min_damping_ratio: 0.05}
      - {band_hz: [0.53, 0.7], kind: inter-area, min_damping_ratio: 0.05}
      - {band_hz: [1.2, 1.4], kind: inter-area, min_damping_ratio: 0.05}
    others_max_loss: 0.005
    others_floor: 0.04
    band_hz: [0.1, 2.5]
simulation:
  # docs/pst-cases.md section 8.1: a load pulse at the all-lines condition, then the trip of
  # line 8-9 (both circuits) from there, 35 s; each ring-down is compared with the linear
  # model of the condition it rings down at, or on the trajectory after the trip (the run's
  # controller in the loop).
  name: scipy-dae
  duration: 35.0
  operating_point: all-lines
  events:
    - {time: 1.0, label: "bus 20 load +10 %", changes: {loads: {"20": {p: 1.1, q: 1.1}}}}
    - {time: 1.2, label: "bus 20 load restored", changes: {}}
    - {time: 15.0, label: "line 8-9 tripped", changes: {lines_out: ["8-9"]}}
  signals: [G9.omega, G14.omega]
  ring_downs:
    - {label: "load pulse", signal: G9.omega, window_s: [1.3, 15.0], band_hz: [0.3, 0.45],
       operating_point: all-lines}
    - {label: "load pulse", signal: G9.omega, window_s: [1.3, 15.0], band_hz: [0.55, 0.7],
       operating_point: all-lines}
    - {label: "line 8-9 trip", signal: G9.omega, window_s: [15.5, 35.0], band_hz: [0.3, 0.45],
       operating_point: line-8-9-out}
    # G13-G16's 0.50 and 0.54 Hz modes from the four speeds fitted jointly (one set of
    # modes, residues per speed: two close modes told apart by their shapes across the
    # machines); on the trajectory averaged over the window, as the closed loop's poles move
    # while it drifts (3.35 % at 15.5 s, 2.73 % at 25 s for the 0.50 Hz mode)
    - {label: "line 8-9 trip", signal: G14.omega,
       with_signals: [G13.omega, G15.omega, G16.omega], window_s: [15.5, 35.0],
       band_hz: [0.45, 0.56], operating_point: line-8-9-out}
    - {label: "line 8-9 trip", signal: G9.omega, window_s: [15.5, 35.0], band_hz: [0.3, 0.45],
       operating_point: trajectory}
    - {label: "line 8-9 trip", signal: G14.omega,
       with_signals: [G13.omega, G15.omega, G16.omega], window_s: [15.5, 35.0],
       band_hz: [0.45, 0.56], operating_point: trajectory, trajectory_average_s: 19.5}
    - {label: "line 8-9 trip", signal: G14.omega,
       with_signals: [G13.omega, G15.omega, G16.omega], window_s: [20.0, 35.0],
       band_hz: [0.45, 0.56], operating_point: trajectory, trajectory_average_s: 15.0}
outputs:
  figures: true
