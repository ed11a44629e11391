# Open-loop modal study of the New England 39-bus system from its MATPOWER file (case39.m,
# shipped with the matpower-case plant): a classical machine on each of the ten generators with
# the plant's documented defaults (H = 5 s, D = 2 pu, X'd = 0.3 pu on each unit's rating), the
# New York equivalent G10 given H = 50 s, constant-admittance loads, angles relative to the
# slack generator G2. Shows the nine electromechanical modes: 0.53 Hz (G10 against the rest)
# and eight between 1.0 and 1.54 Hz, all damped 1-2 % by D alone (no exciters, no PSS).
#
#   tcscframe run cases/matpower-39bus-open-loop.yaml --out runs/matpower-39bus-open-loop
name: matpower-39bus-open-loop
description: >
  New England 39-bus system from a MATPOWER case file, classical machines with default data;
  open-loop modes at the base case and with 10 % less load and generation.
plant:
  name: matpower-case
  parameters:
    file: case39
    machines: {G10: {inertia_h: 50.0}}
    inputs: [G1.Pm]
    outputs: [G1.omega]
lineariser:
  name: analytic
operating_points:
  - name: base
  - name: load-10%
    parameters: {load_scale: 0.9, generation_scale: 0.9}
uncertainty:
  name: polytope
