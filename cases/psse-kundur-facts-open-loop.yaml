# Open-loop modal study of Kundur's two-area system with two FACTS devices, from a PSS/E RAW
# v33 + DYR pair (kundur-two-area-svc.raw / .dyr, shipped with the psse-case plant): the
# GENROU machines of psse-kundur-open-loop (constant field), an SVC at the tie's midpoint bus 8
# (a CSVGN1 record on the RAW generator record that holds it in the load flow: 200 Mvar
# capacitor, 300 MVA reactor, K = 50, holding 1.0 pu) and a TCSC in series with the first
# 7-8 circuit (the facts: parameter, 0.022 pu = 20 % of that circuit's reactance, T = 20 ms).
# The TCSC's reactance set point is the input, the power through it the output.
# OUTCOME (tests/e2e/test_matpower_cases.py): 26 states (23 of the machines, the SVC's lead-lag
# and reactor share, the TCSC's reactance); the inter-area mode at 0.581 Hz (damping 3.7 %;
# 0.543 Hz without the devices: the SVC holds the tie's midpoint voltage), the local modes at
# 1.086 and 1.122 Hz (8.6 %, 8.4 %); with one 8-9 circuit out the inter-area mode slows to
# 0.523 Hz (2.7 %). The slow real mode of constant field voltage keeps the open loop unstable,
# as in psse-kundur-open-loop.
#
#   tcscframe run cases/psse-kundur-facts-open-loop.yaml --out runs/psse-kundur-facts-open-loop
name: psse-kundur-facts-open-loop
description: >
  Kundur two-area system from a PSS/E RAW + DYR pair with an SVC (CSVGN1) at bus 8 and a TCSC
  on a 7-8 circuit; open-loop modes at the base case and with one 8-9 circuit out.
plant:
  name: psse-case
  parameters:
    raw: kundur-two-area-svc.raw
    dyr: kundur-two-area-svc.dyr
    facts:
      TCSC1: {branch: "7-8/1", reactance: 0.022, time_constant: 0.02, limits: [0.0, 0.05]}
    inputs: [TCSC1.Xref]
    outputs: [TCSC1.P]
lineariser:
  name: analytic
operating_points:
  - name: base
  - name: line-8-9-out
    parameters: {lines_out: ["8-9/1"]}
uncertainty:
  name: polytope
