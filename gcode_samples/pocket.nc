(pocket.nc - rectangular pocket 40 x 30 mm, 2 mm deep in two passes, with G64 blending)
(exercises: G64 P tolerance, contour passes with corner arcs, ramped entry)
G21 G90 G17 G94
(no T word: the cutter is the machine's tool section, so no tool table is needed)
S10000 M3 M8
G64 P0.01
G0 X10 Y10 Z5
G1 Z0 F300
G1 X30 Y10 Z-1 F200
G1 X10 Y10
G1 X40 Y10 F600
G3 X45 Y15 R5
G1 Y35
G3 X40 Y40 R5
G1 X10
G3 X5 Y35 R5
G1 Y15
G3 X10 Y10 R5
G1 X30 Y10 Z-2 F200
G1 X40 F600
G3 X45 Y15 I0 J5
G1 Y35
G3 X40 Y40 I-5 J0
G1 X10
G3 X5 Y35 I0 J-5
G1 Y15
G3 X10 Y10 I5 J0
G61
G1 X25 Y25
G0 Z5
M9 M5
M2
