(slot.nc - the seed paper's slotting case: a straight slot along X at constant depth)
(tool: 6 mm two-flute end mill, 1 mm deep, 10000 rpm, feed 450 mm/min)
(program zero on the workpiece top; the default G54 puts it at machine X25 Y25 Z-35)
G21 G90 G17 G94 G54
(no T word: the cutter is the machine's tool section, so no tool table is needed)
S10000 M3
G0 Z5
G0 X0 Y20
G1 Z-1 F300
G1 X60 F450
G0 Z5
G0 X0 Y0
M5
M2
