# Coordinated generator PSSs for the IEEE 39-bus New England system (PST's datane.m, as in
# pst-39bus-open-loop.yaml: two-axis machines, DC1 exciters on G1-G9, G10 the New York
# equivalent without exciter) over four operating conditions: all lines in service, line 1-39
# out (G10 then hangs on line 9-39 alone and the inter-area mode is unstable, -2.8 %), and
# +-10 % load (generation scaled alike). One change to the file (the small-signal variant):
# G5's DC1 regulator limits widened (see exc_con below). Each PSS reads its own machine's speed
# and drives its own exciter reference (decentralised: a block-diagonal controller), washout +
# two lead-lag stages + gain per machine.
#
# Sites: G9, G7 and G3, the siting stage's proposal with up to three sites per mode (the
# `siting:` section): G9 is the best exciter for both modes below 1 Hz, G7 and G3 the next
# for the inter-area mode; G9 alone cannot bring that mode to 5 % at line 1-39 out
# (docs/pst-cases.md section 9).
# Specification (validation.modes): every electromechanical mode below 1 Hz at >= 5 % at every
# condition; every other electromechanical mode not made worse by more than 0.5 points nor
# below 4 % when it has 4 % in open loop; nothing unstable.
# Outcome (section 9): met, every mode below 1 Hz at >= 5.19 %; design and verification in
# under a minute (about 15 s of CPU).
#
#   tcscframe run cases/pst-39bus-coordinated-damping.yaml --out runs/pst-39bus-coordinated-damping
name: pst-39bus-coordinated-damping
description: >
  Generator PSSs on the IEEE 39-bus New England system, each from its own speed, designed
  together for the engineer's specification over four operating conditions.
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
# G9 alone reaches both modes below 1 Hz but cannot bring the inter-area mode to 5 % at line
# 1-39 out: each mode is covered by up to three of the sites within a tenth of the best
siting: {pairing: local, reach_fraction: 0.1, sites_per_mode: 3, top: 5}
synthesis:
  name: coordinated
  parameters:
    structure: decentralised
    devices:
      - {input: G9.omega, output: G9.Vref}
      - {input: G7.omega, output: G7.Vref}
      - {input: G3.omega, output: G3.Vref}
    block:
      form: lead-lag
      stages: 2
      washout_time_constant_s: 10.0
      max_peak_gain: 400.0        # pu Vref per pu speed, at every frequency
      max_stage_ratio: 20.0
      time_constant_range_s: [0.01, 3.0]
    method: quasi-newton
    random_starts: 1              # the seeded perturbation ends best (+0.0019; residue -0.0071)
    max_iterations: 100           # per L-BFGS run; 150 gave the same margin to 5e-7
    wall_time_s: 600
  specification:
    min_damping_ratio: 0.05
# every electromechanical mode below 1 Hz at >= 5 %; the others within 0.5 points of open loop
validation:
  lmi: false
  interior_samples: 0
  modes:
    targets:
      - {band_hz: [0.1, 1.0], min_damping_ratio: 0.05}
    others_max_loss: 0.005
    others_floor: 0.04
    band_hz: [0.1, 2.5]
outputs:
  figures: false
