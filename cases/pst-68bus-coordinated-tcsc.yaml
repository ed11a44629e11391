# A TCSC on tie line 42-41 and two generator PSSs (G9, G8) for the 68-bus system, beside the
# PSS-only design pst-68bus-coordinated-damping.yaml: the same plant (small-signal variant,
# DC1 exciters K_A = 30 on G1-G9, no PSS), the same four conditions (all lines, line 8-9
# out, +-10 % load) and the same engineer's specification, with every inter-area mode a
# target -- also the 0.49-0.52 Hz (G14 against G16) and 0.79 Hz (G15 against G14) modes,
# which no exciter reaches (docs/pst-cases.md section 8.2).
#
# Sites: the siting stage ranks the nine exciters and a TCSC on each of the 66 transmission
# lines (tcsc_candidate_lines: all), each from its own signal. It proposes G9, a TCSC on
# 41-40 and G8; the TCSC sits on 42-41 instead, the next line for the 0.79 Hz mode, whose
# residues reach the two modes (0.106 and 0.020 pu power per pu susceptance per second, 7
# and 0.4 times 41-40's) and leave the 1.27-1.35 Hz modes of the PSSs alone (1e-5 against
# 41-40's 1.2e-2): with 41-40 the design misses the specification (section 8.2).
# Each device: washout 10 s + two lead-lag stages + gain (order 3), stable, a peak-gain
# bound by construction: 40 pu susceptance per pu power for the TCSC, 400 pu Vref per pu
# speed for the PSSs.
# Outcome (section 8.2): met, every inter-area mode >= 5.29 % at the four conditions; two
# starts (random_starts: 1), the better polished (about 800 evaluations, 50 s of CPU).
#
#   tcscframe run cases/pst-68bus-coordinated-tcsc.yaml --out runs/pst-68bus-coordinated-tcsc
name: pst-68bus-coordinated-tcsc
description: >
  A TCSC on tie line 42-41 (from the line's own power) and PSSs on G9 and G8 (each from its own
  speed) designed together for the engineer's specification over four operating conditions
  of the 68-bus system, every inter-area mode a target.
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
      # PST's tcsc (T B' = K sig - B, a series susceptance beside line 42-41, 0 at rest):
      # K = 1, T = 0.05 s, B within +-1 pu (6 % of the line's susceptance 1/0.06; the
      # limits act in simulation, not in this small-signal design)
      tcsc_con: [[1, 42, 41, 1.0, 0.05, 1.0, -1.0]]
    areas: {NETS: [1, 2, 3, 4, 5, 6, 7, 8, 9], NYPS: [10, 11, 12, 13], area-3: [14],
            area-4: [15], area-5: [16]}
    tcsc_candidate_lines: all   # the siting stage ranks a TCSC on every line too
    inputs: [TCSC1.B, G9.Vref, G8.Vref]
    outputs: [line42-41.P, G9.omega, G8.omega]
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
      # the TCSC from its own line's active power (pu susceptance per pu power on 100 MVA)
      - {input: line42-41.P, output: TCSC1.B, block: {max_peak_gain: 40.0}}
      - {input: G9.omega, output: G9.Vref}
      - {input: G8.omega, output: G8.Vref}
    block:
      form: lead-lag
      stages: 2
      washout_time_constant_s: 10.0
      max_peak_gain: 400.0        # pu Vref per pu speed, at every frequency
      max_stage_ratio: 20.0
      time_constant_range_s: [0.01, 3.0]   # each stage's pole T2; its T1 = ratio x T2 (<= 60 s)
    method: quasi-newton
    random_starts: 1     # two starts: the residue start and one seeded perturbation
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
      - {band_hz: [0.45, 0.53], kind: inter-area, min_damping_ratio: 0.05}
      - {band_hz: [0.53, 0.7], kind: inter-area, min_damping_ratio: 0.05}
      - {band_hz: [0.7, 0.9], kind: inter-area, min_damping_ratio: 0.05}
      - {band_hz: [1.2, 1.4], kind: inter-area, min_damping_ratio: 0.05}
    others_max_loss: 0.005
    others_floor: 0.04
    band_hz: [0.1, 2.5]
outputs:
  figures: false
