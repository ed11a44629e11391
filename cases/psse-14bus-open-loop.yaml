# Open-loop modal study of the IEEE 14-bus system from a PSS/E RAW v33 file (case14.raw, shipped
# with the psse-case plant; no DYR file): a classical machine on each of the five generators
# with the documented defaults (H = 5 s, D = 2 pu, X'd = 0.3 pu on each unit's MBASE),
# constant-admittance loads, angles relative to the slack generator G1. Shows the four
# electromechanical modes between 1.33 and 1.85 Hz, damped 0.9-1.2 % by D alone.
#
#   tcscframe run cases/psse-14bus-open-loop.yaml --out runs/psse-14bus-open-loop
name: psse-14bus-open-loop
description: >
  IEEE 14-bus system from a PSS/E RAW file, classical machines with default data; open-loop
  modes at the base case and with 10 % more load and generation.
plant:
  name: psse-case
  parameters:
    raw: case14.raw
    inputs: [G2.Pm]
    outputs: [G2.omega]
lineariser:
  name: analytic
operating_points:
  - name: base
  - name: load+10%
    parameters: {load_scale: 1.1, generation_scale: 1.1}
uncertainty:
  name: polytope
