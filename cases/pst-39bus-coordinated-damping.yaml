# Coordinated generator PSSs for the IEEE 39-bus New England system (PST's datane.m, as in
# pst-39bus-open-loop.yaml: two-axis machines, DC1 exciters on G1-G9, G10 the New York
# equivalent without exciter) with turbine-governors on every machine, over four operating
# conditions: all lines in service, line 1-39 out (G10 then hangs on line 9-39 alone and the
# inter-area mode falls to 0.38 Hz at 1.15 %), and +-10 % load (generation scaled alike).
# Changes to the file (the small-signal variant): G5's DC1 regulator limits widened (see
# exc_con below), and PST's tg governors added (tg_con below; a modelling choice of the case).
# Each PSS reads its own machine's speed and drives its own exciter reference (decentralised:
# a block-diagonal controller), washout + three lead-lag stages + gain per machine.
#
# Sites: G9, G7 and G3, the siting stage's proposal with up to three sites per mode (the
# `siting:` section): G9 is the best exciter for both modes below 1 Hz, G7 and G3 the next
# for the inter-area mode (docs/pst-cases.md section 9).
# Specification (validation.modes): every electromechanical mode below 1 Hz (the governors'
# 0.08 Hz mode included) at >= 5 % at every condition; every other electromechanical mode not
# made worse by more than 0.5 points nor below 4 % when it has 4 % in open loop; nothing
# unstable.
# Outcome (section 9): met, every mode below 1 Hz at >= 5.10 % (smallest margin +0.0010);
# about 140 s by the run's clock on the loaded shared machine.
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
# G9 is the best site for both modes below 1 Hz: each mode is covered by up to three of the
# sites within a tenth of the best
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
      stages: 3                   # two stages cannot reach 5 % with the governors (section 9)
      washout_time_constant_s: 10.0
      max_peak_gain: 400.0        # pu Vref per pu speed, at every frequency
      max_stage_ratio: 20.0
      time_constant_range_s: [0.01, 3.0]
    method: quasi-newton
    random_starts: 1              # the seeded perturbation ends best (section 9)
    max_iterations: 100           # per L-BFGS run
    wall_time_s: 600
  specification:
    min_damping_ratio: 0.05
# every electromechanical mode below 1 Hz (the governors' near 0.08 Hz included) at >= 5 %; the
# others within 0.5 points of open loop
validation:
  lmi: false
  interior_samples: 0
  modes:
    targets:
      - {band_hz: [0.05, 1.0], min_damping_ratio: 0.05}
    others_max_loss: 0.005
    others_floor: 0.04
    band_hz: [0.05, 2.5]
outputs:
  figures: false
