# The 3-SPS-1S with its platform joints turned 60 degrees against the base joints.
# The legs are no longer radial at phi = psi = 0, which removes the paper's singular
# locus there (see PAPER_NOTES: "Moving the platform joints by 30 or 60 degrees").
defaults:
  - 3sps
  - _self_
name: 3sps_offset60
platform_angles_deg: [150.0, 270.0, 30.0]
