# Open-loop modal study of Kundur's two-area system from a PSS/E RAW v33 + DYR pair
# (kundur-two-area.raw / .dyr, shipped with the psse-case plant, written from Kundur 1994
# Example 12.6): a GENROU machine on each of the four generators (saturation neglected, D = 0,
# constant field voltage: no exciter record), constant-admittance loads, angles relative to
# G3 (the swing bus). Shows the inter-area mode at 0.54 Hz (damping 3.6 %) and the two local
# modes at 1.08 and 1.12 Hz (8.7-8.9 %); the slow real mode at +0.021 1/s (the field flux of
# machines with constant Efd against constant mechanical power) makes the open loop unstable,
# as for the kundur-two-area plant with field_voltage: constant. With one 8-9 circuit out the
# inter-area mode slows to 0.42 Hz (5.0 %).
#
#   tcscframe run cases/psse-kundur-open-loop.yaml --out runs/psse-kundur-open-loop
name: psse-kundur-open-loop
description: >
  Kundur two-area system from a PSS/E RAW + DYR pair (GENROU machines, constant field);
  open-loop modes at the base case and with one 8-9 circuit out.
plant:
  name: psse-case
  parameters:
    raw: kundur-two-area.raw
    dyr: kundur-two-area.dyr
    inputs: [G1.Pm]
    outputs: [line7-8.P]
lineariser:
  name: analytic
operating_points:
  - name: base
  - name: line-8-9-out
    parameters: {lines_out: ["8-9/1"]}
uncertainty:
  name: polytope
