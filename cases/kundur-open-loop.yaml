# Open-loop modal study of the paper's five operating points (Kuiava, Ramos, Bretas 2007, Fig. 5)
# on the full four-machine model: electromechanical modes per point, classified as inter-area
# or local, and the eigenvalue map with the 5 % damping line.
name: kundur-open-loop
description: >
  Kundur two-area system with a TCSC compensating 40 % of the tie-line reactance; all four
  machines with static exciters (Ke = 200, Te = 0.01 s); open loop at the paper's five
  operating points.
plant:
  name: kundur-two-area
  parameters:
    variant: full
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
