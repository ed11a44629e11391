# The 68-bus system's two coordinated designs side by side (docs/pst-cases.md section 8.2):
# three generator PSSs (G9, G5, G8; ../pst-68bus-coordinated-damping.yaml) and a TCSC on
# line 42-41 with PSSs on G9 and G8 (../pst-68bus-coordinated-tcsc.yaml), the same plant,
# four conditions and engineer's specification (the TCSC design targets every inter-area
# mode). study.md tabulates, per operating point, every inter-area mode's damping in open
# loop and with each design, the other modes' least damped, and each device's peak-gain bound.
#
#   tcscframe study cases/studies/pst-68bus-pss-vs-tcsc.yaml --out runs/pst-68bus-pss-vs-tcsc
name: pst-68bus-pss-vs-tcsc
description: >
  Coordinated damping of the 68-bus system with generator PSSs only and with a TCSC on line
  42-41: damping per mode and operating point, and controller effort, side by side.
base: ../pst-68bus-coordinated-damping.yaml
max_wall_time: 900
axes:
  base: [../pst-68bus-coordinated-damping.yaml, ../pst-68bus-coordinated-tcsc.yaml]
