(arcs.nc - arcs and full circles with I J and R, R<0, and a helical entry)
(exercises: G2/G3 in IJK and R form, G91 arcs, full circles, P turns, G18 arcs)
G21 G90 G17 G94
(no T word: the cutter is the machine's tool section, so no tool table is needed)
S10000 M3
G0 X25 Y25 Z2
G1 Z0 F300
(helix down 2 mm in two turns around a centre 5 mm away)
G2 X25 Y25 Z-2 I5 J0 P2 F400
G2 X25 Y25 I5 J0 F600
G0 Z2
G0 X0 Y0
G1 Z-1 F300
G2 X20 Y0 R10 F600
G3 X40 Y0 R10
G2 X40 Y20 R-10
G91 G3 X-10 Y10 I-10 J0
G90 G1 X10 Y30
G18 G2 X20 Z-1 I5 K0
G17 G0 Z5
G0 X0 Y0
M5
M2
