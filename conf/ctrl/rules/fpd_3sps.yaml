# F-PD rule base for the 3-SPS-1S (paper section 5.4.2, Table 1).
# Membership functions live on the normalised universe [-1, 1]; the controller's scaling
# gains map the tracking error, its rate and the control effort onto it. Inputs beyond
# the universe saturate (they are clipped to [-1, 1]). Triangles inside, trapezoids at the
# ends whose shoulders stay at 1 out to the universe edges; neighbours overlap so that the
# memberships of every input sum to 1 (some rule always fires). Every breakpoint must lie
# on the `resolution`-point grid of [-1, 1] (here a multiple of 0.01).
name: fpd_3sps
description: F-PD rule base for the 3-SPS-1S
resolution: 201           # points of the output universe used for the centroid
inputs:
  - name: e
    description: tracking error, normalised
    labels: [NB, NS, ZE, PS, PB]
    mfs:
      NB: {shape: trapezoid, params: [-1.0, -1.0, -0.6, -0.3]}
      NS: {shape: triangle, params: [-0.6, -0.3, 0.0]}
      ZE: {shape: triangle, params: [-0.3, 0.0, 0.3]}
      PS: {shape: triangle, params: [0.0, 0.3, 0.6]}
      PB: {shape: trapezoid, params: [0.3, 0.6, 1.0, 1.0]}
  - name: de
    description: rate of the tracking error, normalised
    labels: [NB, NS, ZE, PS, PB]
    mfs:
      NB: {shape: trapezoid, params: [-1.0, -1.0, -0.6, -0.3]}
      NS: {shape: triangle, params: [-0.6, -0.3, 0.0]}
      ZE: {shape: triangle, params: [-0.3, 0.0, 0.3]}
      PS: {shape: triangle, params: [0.0, 0.3, 0.6]}
      PB: {shape: trapezoid, params: [0.3, 0.6, 1.0, 1.0]}
output:
  name: u
  description: control effort, normalised
  labels: [NB, NS, ZE, PS, PB]
  mfs:
    NB: {shape: trapezoid, params: [-1.0, -1.0, -0.6, -0.3]}
    NS: {shape: triangle, params: [-0.6, -0.3, 0.0]}
    ZE: {shape: triangle, params: [-0.3, 0.0, 0.3]}
    PS: {shape: triangle, params: [0.0, 0.3, 0.6]}
    PB: {shape: trapezoid, params: [0.3, 0.6, 1.0, 1.0]}
# Rows: e; columns: de, in the order NB NS ZE PS PB.
rules:
  NB: [NB, NB, NB, NS, ZE]
  NS: [NB, NB, NS, ZE, PS]
  ZE: [NB, NS, ZE, PS, PB]
  PS: [NS, ZE, PS, PB, PB]
  PB: [ZE, PS, PB, PB, PB]
