%
O4100 (Plate Edge And Slot);
(Minimill);
(1/8/2024);
(Haas Mini Mill);
(G54 X0 Y0 Top Left Corner of Part);
(Z0 Top of Part);
(Tools: T01 1/2" Endmill, Square, 3 Flute, 1" LOC, 3" Offset H#);
(Tools: T02 1/8" Endmill, Square, 2 Flute, .375" LOC, 2" Offset H#);
G20 (Inches);
G90 (Absolute Position);
G17 (XY Plane Selection);
G94 (Feed Per Minute);
G49 (Cancel G43/G44/G143);
G40 (Cancel Cutter Compensation);
G80 (Cancel Canned Cycle);

(Face Edge);
N101 M01 (Optional Program Stop);
M06 T1 (1/2" Endmill);
G54 G00 X-.4 Y-.3 (Coordinate System);
G43 H1 (Tool Length Compensation);
M03 S3000 (Spindle Forward Command);
M08 (Coolant On);
G00 Z.1;
G01 Z-.05 F10.;
X1.6 F12.;
G00 Z.1;
M09 (Coolant Off);
M05 (Spindle Stop);
G53 G00 Z0.;

(Slot);
N102 M01 (Optional Program Stop);
M06 T2 (1/8" Endmill);
G54 G00 X.25 Y-.75 (Coordinate System);
G43 H2 (Tool Length Compensation);
M03 S8000 (Spindle Forward Command);
G00 Z.1;
G01 Z-.03 F4.;
X1.25 F8.;
G00 Z.1;
M05 (Spindle Stop);
G53 G00 Z0.;
M30 (End of Program);
%
