(drilling.nc - a hole pattern with G81 spot drilling and G83 peck drilling, G98/G99)
(exercises: canned cycles with retract to the initial level and to R, repeats with L in G91)
G21 G90 G17 G94
(no T word: the cutter is the machine's tool section, so no tool table is needed)
S6000 M3
G0 X0 Y0 Z10
G98 G81 X10 Y10 Z-1 R2 F200
X30
X50
G99 G83 X10 Y30 Z-8 R1 Q2 F150
X30
X50
G80
G0 Z10
G0 X10 Y50
G91 G98 G81 X10 Y0 Z-3 R-8 L3 F200
G90 G80
G0 Z10
M5
M2
