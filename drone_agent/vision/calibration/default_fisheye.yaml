# Skydrop default downward fisheye calibration, 900 x 720.
# A real OCamCalib result for a 640 x 480 fisheye (a0=-325.89, a1=0, a2=8.612e-4,
# a3=-3.554e-8, a4=6.738e-9; xc(row)=261.74, yc(col)=326.94; c=1.00197, d=0.00140,
# e=0.000113) rescaled per axis to 900 x 720 with FisheyeModel.scaled (sx=1.40625,
# sy=1.5); inv_poly fitted as OCamCalib's findinvpoly does. Format: see
# drone_agent/vision/fisheye.py. The mount puts the lens 0.25 m ahead of the
# centre of mass and 0.20 m below it (in front of the cargo box), looking down.
width: 900
height: 720
poly:
- -458.2828125
- 0.0
- 0.0006124088888888889
- -1.797183209876543e-08
- 2.422944131687243e-09
inv_poly:
- 572.7603656506476
- 228.67749579712927
- -20.417518925861092
- 59.85909202040348
- -5.112867852118621
- 41.21321735695554
- 131.99952043053477
- 151.62320297722945
- -86.62406730500571
- -400.7661080547017
- -383.69988767911065
- -156.03438575504077
- -23.74365812489063
center_row: 392.86
center_col: 459.9625
c: 1.068768
d: 0.0014933333333333333
e: 0.000113
mount:
  position_body_m:
  - 0.25
  - 0.0
  - 0.2
  rotation_rpy_deg:
  - 0
  - 0
  - 0
