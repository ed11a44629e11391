# TCSC power-oscillation damping (POD) on the NETS-NYPS tie 1-30 of the 68-bus system
# (small-signal variant of pst-68bus-open-loop.yaml): a PST tcsc (tcsc.m: T B' = K sig - B,
# a series susceptance between buses 1 and 30 that modulates the tie, 0 at rest) with
# K = 1, T = 0.05 s; input TCSC1.B (its modulation signal), output the active power of the
# parallel tie line1-30.P (pu on 100 MVA, from end); four operating conditions (all lines,
# line 8-9 out, load +-10 %); specification zeta >= 5 % on the polytope of 123-state models.
#
# The pre-flight diagnosis of dstab-lmi proves this one-region design infeasible in seconds,
# before any LMI (exit 3, record written, no controller): 17 modes the TCSC on line 1-30 cannot move
# (docs/pst-cases.md section 7). The design that damps the inter-area modes with generator
# PSSs and the engineer's specification is cases/pst-68bus-coordinated-damping.yaml (section 8).
#
# A test fixture, not a shipped case (tests/e2e/test_shipped_cases.py runs it to this outcome):
#   tcscframe run tests/e2e/data/pst-68bus-single-tcsc-pod.yaml --out runs/pst-68bus-single-tcsc-pod
name: pst-68bus-single-tcsc-pod
description: >
  TCSC POD controller on tie line 1-30 of the 68-bus system from the tie's active power,
  four operating conditions (all lines, line 8-9 out, load +-10 %), minimum damping 5 %.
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
      tcsc_con: [[1, 1, 30, 1.0, 0.05, 0.05, -0.05]]
    areas: {NETS: [1, 2, 3, 4, 5, 6, 7, 8, 9], NYPS: [10, 11, 12, 13], area-3: [14],
            area-4: [15], area-5: [16]}
    inputs: [TCSC1.B]
    outputs: [line1-30.P]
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
synthesis:
  name: dstab-lmi
  specification:
    min_damping_ratio: 0.05
  solver:
    name: auto
validation:
  lmi: false
  interior_samples: 20
  seed: 15
