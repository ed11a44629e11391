# Variant of kundur-tcsc-2007.yaml with zeta_0 = 0.08 on the design polytope. With the paper's
# 0.05 the full-order controller keeps only 3.3 % on the full four-machine model (case 2): the
# infinite-bus design model misplaces the inter-area mode. Designing for 8 % leaves room for that
# model error (measured: 5.8 % minimum on the full model at all 17 points, full and reduced).
# The paper, end to end: Kuiava, Ramos & Bretas, "Robust design of a TCSC supplementary
# controller to damp inter-area oscillations", IEEE PES General Meeting 2007.
#
# Design model: generator G3 as infinite bus, 23 states (3 x (6 + AVR) + TCSC + washout),
# input u = Xsup (pu), output y = washed-out tie-line power deviation (pu on 100 MVA).
# Polytope: the paper's five operating points. Specification: zeta >= 5 % on the whole polytope.
# Controller: full order, reduced by balanced truncation to order 4 (the paper's order), then
# verified on the polytope and on the full four-machine model at the five vertices and at the
# intermediate points +-2, +-5, +-7 % of each load direction; nonlinear simulation of the
# paper's disturbance (both loads +10 % at t = 2 s, removed at 2.5 s).
name: kundur-tcsc-2007-zeta8
description: >
  Robust TCSC supplementary damping controller for Kundur's two-area system (the paper's
  setup), designed for 8 % on the design polytope so that 5 % holds on the full model.
plant:
  name: kundur-two-area
  parameters:
    variant: design
    infinite_bus: G3
    tcsc_compensation: 0.40
lineariser:
  name: analytic
operating_points:
  - name: base
  - name: case-2
    parameters: {loads: {L7: {p: 1.1, q: 1.1}, L9: {p: 1.1, q: 1.1}}}
  - name: case-3
    parameters: {loads: {L7: {p: 0.9, q: 0.9}, L9: {p: 0.9, q: 0.9}}}
  - name: case-4
    parameters: {loads: {L7: {p: 1.1, q: 1.1}, L9: {p: 0.9, q: 0.9}}}
  - name: case-5
    parameters: {loads: {L7: {p: 0.9, q: 0.9}, L9: {p: 1.1, q: 1.1}}}
uncertainty:
  name: polytope
synthesis:
  name: dstab-lmi
  specification:
    min_damping_ratio: 0.08
  solver:
    name: auto
reduction:
  name: balanced-truncation
  order: 4
  compare: [residualisation]
validation:
  lmi: true
  interior_samples: 200
  seed: 2007
  plant_parameters:
    variant: full
  operating_points:
    - {name: both+2%, parameters: {loads: {L7: {p: 1.02, q: 1.02}, L9: {p: 1.02, q: 1.02}}}}
    - {name: both-2%, parameters: {loads: {L7: {p: 0.98, q: 0.98}, L9: {p: 0.98, q: 0.98}}}}
    - {name: both+5%, parameters: {loads: {L7: {p: 1.05, q: 1.05}, L9: {p: 1.05, q: 1.05}}}}
    - {name: both-5%, parameters: {loads: {L7: {p: 0.95, q: 0.95}, L9: {p: 0.95, q: 0.95}}}}
    - {name: both+7%, parameters: {loads: {L7: {p: 1.07, q: 1.07}, L9: {p: 1.07, q: 1.07}}}}
    - {name: both-7%, parameters: {loads: {L7: {p: 0.93, q: 0.93}, L9: {p: 0.93, q: 0.93}}}}
    - {name: L1+2%/L2-2%, parameters: {loads: {L7: {p: 1.02, q: 1.02}, L9: {p: 0.98, q: 0.98}}}}
    - {name: L1-2%/L2+2%, parameters: {loads: {L7: {p: 0.98, q: 0.98}, L9: {p: 1.02, q: 1.02}}}}
    - {name: L1+5%/L2-5%, parameters: {loads: {L7: {p: 1.05, q: 1.05}, L9: {p: 0.95, q: 0.95}}}}
    - {name: L1-5%/L2+5%, parameters: {loads: {L7: {p: 0.95, q: 0.95}, L9: {p: 1.05, q: 1.05}}}}
    - {name: L1+7%/L2-7%, parameters: {loads: {L7: {p: 1.07, q: 1.07}, L9: {p: 0.93, q: 0.93}}}}
    - {name: L1-7%/L2+7%, parameters: {loads: {L7: {p: 0.93, q: 0.93}, L9: {p: 1.07, q: 1.07}}}}
simulation:
  name: scipy-dae
  duration: 15.0
  operating_point: base
  plant_parameters:
    variant: full
    outputs: [Ptie_washout, Ptie]
    tcsc_limits: [0.9, 1.1]     # our reading of "1 % to 10 % of the TCSC reactance"
  events:
    - {time: 2.0, label: "both loads +10 %", changes: {loads: {L7: {p: 1.1, q: 1.1}, L9: {p: 1.1, q: 1.1}}}}
    - {time: 2.5, label: "loads restored", changes: {loads: {}}}
  signals: [Ptie, G1.omega, G2.omega, TCSC.X]
outputs:
  figures: true
  report: true
  controller_formats: [npz, mat]
