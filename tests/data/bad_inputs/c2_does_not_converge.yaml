# A turn of ~150° in 2 ms (after 2302 s at rest), then intervals of 1001 s and 10 000 s: the C2
# rate equations stop at a relative change of ~2.5e-12, above their tolerance (rates of ~2000
# rad/s leave rounding above it), so the solver says it did not converge and the command exits
# 1: the work failed, the file is well formed. Found by searching programs with extreme
# interval ratios; it depends on the solver's numerics: if the solver learns to finish here,
# the bad-input rows that use this file need another such program.
keyframes:
  - {t: 2302.016, euler_deg: {seq: ZYX, angles: [-10.1, 1.6, 0.1]}}
  - {t: 2302.018, euler_deg: {seq: ZYX, angles: [-152.8, 35.8, 167.2]}}
  - {t: 3303.018, euler_deg: {seq: ZYX, angles: [68.3, -19.2, -124.5]}}
  - {t: 13303.018, euler_deg: {seq: ZYX, angles: [119.8, 8.5, -164.1]}}
