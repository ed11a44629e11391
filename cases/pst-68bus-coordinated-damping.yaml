# Coordinated generator PSSs for the 68-bus system (small-signal variant of
# pst-68bus-open-loop.yaml: DC1 exciters K_A = 30 on G1-G9, no PSS) over four operating
# conditions: all lines in service, line 8-9 out, and +-10 % load (generation scaled alike).
# Each PSS reads its own machine's speed and drives its own exciter reference (decentralised:
# a block-diagonal controller), washout + two lead-lag stages + gain per machine.
#
# Sites: G9, G5 and G8, the set the siting stage (the `siting:` section, in the report)
# proposes for the inter-area modes of these four conditions (docs/pst-cases.md section 8).
# Specification (validation.modes): the inter-area modes the exciters reach (0.37-0.41 Hz,
# 0.54-0.66 Hz, 1.27-1.35 Hz) at >= 5 % at every condition; every other electromechanical
# mode -- among them the 0.5 Hz and 0.79 Hz inter-area modes of G14-G16, which the exciters
# barely reach (residues 25 and 1000 times smaller than G9's on the 0.39 Hz mode) -- not made
# worse by more than 0.5 points nor below 4 % when it has 4 % in open loop; nothing unstable.
# Outcome (section 8): met, the targets at >= 5.03 %; four starts, the best two refined and
# the best of those polished (about 1 300 evaluations: 52 s of design on a lightly loaded
# 2-core machine, twice that when it is busy).
#
#   tcscframe run cases/pst-68bus-coordinated-damping.yaml --out runs/pst-68bus-coordinated-damping
name: pst-68bus-coordinated-damping
description: >
  Three generator PSSs (G9, G5, G8, each from its own speed) designed together for the
  engineer's specification over four operating conditions of the 68-bus system.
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
siting: {pairing: local, kind: inter-area, top: 3}
synthesis:
  name: coordinated
  parameters:
    structure: decentralised
    devices:
      - {input: G9.omega, output: G9.Vref}
      - {input: G5.omega, output: G5.Vref}
      - {input: G8.omega, output: G8.Vref}
    block:
      form: lead-lag
      stages: 2
      washout_time_constant_s: 10.0
      max_peak_gain: 400.0        # pu Vref per pu speed, at every frequency
      max_stage_ratio: 20.0
      time_constant_range_s: [0.01, 3.0]   # each stage's pole T2; its T1 = ratio x T2 (<= 60 s)
    method: quasi-newton
    random_starts: 3
    max_iterations: 150
    wall_time_s: 600
  specification:
    min_damping_ratio: 0.05
validation:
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
outputs:
  figures: false
