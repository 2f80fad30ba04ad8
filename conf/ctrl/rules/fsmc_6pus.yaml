# F-SMC rule base for the 6-PUS (paper section 5.5.2), one per Euler angle.
# One input, the sliding variable s; the output is the fuzzy term w added to the SMC law
# (Eq. 20). Membership functions live on the normalised universe [-1, 1]; s beyond the
# universe saturates (it is clipped to [-1, 1]). Triangles inside, trapezoids at the ends
# whose shoulders stay at 1 out to the universe edges; neighbours overlap so that the
# memberships sum to 1 (some rule always fires). Every breakpoint must lie on the
# `resolution`-point grid of [-1, 1] (here a multiple of 0.01).
# The 6-PUS variant differs from the 3-SPS-1S one in two rules: NS -> PB and PS -> NB.
name: fsmc_6pus
description: F-SMC rule base for the 6-PUS
resolution: 201           # points of the output universe used for the centroid
inputs:
  - name: s
    description: sliding variable, normalised
    labels: [NB, NM, NS, ZE, PS, PM, PB]
    mfs:
      NB: {shape: trapezoid, params: [-1.0, -1.0, -0.75, -0.5]}
      NM: {shape: triangle, params: [-0.75, -0.5, -0.25]}
      NS: {shape: triangle, params: [-0.5, -0.25, 0.0]}
      ZE: {shape: triangle, params: [-0.25, 0.0, 0.25]}
      PS: {shape: triangle, params: [0.0, 0.25, 0.5]}
      PM: {shape: triangle, params: [0.25, 0.5, 0.75]}
      PB: {shape: trapezoid, params: [0.5, 0.75, 1.0, 1.0]}
output:
  name: w
  description: fuzzy control term, normalised
  labels: [NB, NM, NS, ZE, PS, PM, PB]
  mfs:
    NB: {shape: trapezoid, params: [-1.0, -1.0, -0.75, -0.5]}
    NM: {shape: triangle, params: [-0.75, -0.5, -0.25]}
    NS: {shape: triangle, params: [-0.5, -0.25, 0.0]}
    ZE: {shape: triangle, params: [-0.25, 0.0, 0.25]}
    PS: {shape: triangle, params: [0.0, 0.25, 0.5]}
    PM: {shape: triangle, params: [0.25, 0.5, 0.75]}
    PB: {shape: trapezoid, params: [0.5, 0.75, 1.0, 1.0]}
# s -> w
rules:
  NB: PB
  NM: PM
  NS: PB
  ZE: ZE
  PS: NB
  PM: NM
  PB: NB
